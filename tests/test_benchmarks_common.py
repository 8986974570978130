"""The benchmark helpers' records: what machine a number was measured on."""

from __future__ import annotations

import json

import torch

from upright.benchmarks.common import save_json
from upright.runs import cpu_model, machine_identity

X86 = """processor\t: 0
vendor_id\t: AuthenticAMD
model name\t: AMD EPYC 9R14 96-Core Processor
flags\t\t: fpu vme
"""


def test_cpu_model_reads_the_model_name_line():
    assert cpu_model(X86) == "AMD EPYC 9R14 96-Core Processor"
    assert cpu_model("processor\t: 0\nHardware\t: BCM2835\n") == "BCM2835"
    assert cpu_model("") and cpu_model("model name\t:\n")  # falls back to platform, never empty


def test_machine_identity_names_this_torch_and_its_threads():
    machine = machine_identity()
    assert machine["torch"] == torch.__version__ and machine["threads"] == torch.get_num_threads()
    assert machine["cores"] and machine["cpu"]
    assert machine["gpu"] == (torch.cuda.get_device_name(0) if torch.cuda.is_available() else None)


def test_save_json_records_the_machine_unless_the_data_names_one(tmp_path):
    save_json(tmp_path / "a.json", {"rows": {"x": 1.0}})
    saved = json.loads((tmp_path / "a.json").read_text())
    assert saved["rows"] == {"x": 1.0} and saved["machine"]["torch"] == torch.__version__
    save_json(tmp_path / "b.json", {"machine": {"cpu": "given"}})
    assert json.loads((tmp_path / "b.json").read_text())["machine"] == {"cpu": "given"}
    save_json(None, {"rows": {}})  # no path: nothing written, no error
