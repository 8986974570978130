# Metrics as CSV inside the run directory (always available, nothing leaves the machine).
csv:
  _target_: lightning.pytorch.loggers.CSVLogger
  save_dir: ${paths.output_dir}
  name: csv
  version: ""
