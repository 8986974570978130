# The authors' label lists: "tilted_path lut_path pitch roll" (integer degrees), one per split.
# mode=regenerate tilts the upright images (_R512 -> _Up512) on the fly by the listed angles;
# mode=precomputed reads their tilted images and .mat LUTs (converted to our frame).
_target_: upright.data.PanoramaDataModule
height: 256
batch_size: 6
eval_batch_size: 1
num_workers: 6
pin_memory: true
tilt: ${tilts}
corruption: ${corruption}
augmentation:
  yaw: false            # their lists fix one tilt per image; yaw/flip would change it
  flip: 0.0
  brightness: 0.0
  contrast: 0.0
  saturation: 0.0
  splice: 0.0           # P(longitudes or a polar cap come from another upright sample)
source:
  list_dir: ???         # folder with train_label.txt, val_label.txt, test_label.txt
  mode: regenerate      # regenerate | precomputed
  path_map: {}          # e.g. {"H:/SUN360/": "/data/sun360/"}
train:
  _target_: upright.data.SplitListPanoramas
  _partial_: true
  list_file: ${data.source.list_dir}/train_label.txt
  mode: ${data.source.mode}
  path_map: ${data.source.path_map}
val:
  _target_: upright.data.SplitListPanoramas
  _partial_: true
  list_file: ${data.source.list_dir}/val_label.txt
  mode: ${data.source.mode}
  path_map: ${data.source.path_map}
test:
  _target_: upright.data.SplitListPanoramas
  _partial_: true
  list_file: ${data.source.list_dir}/test_label.txt
  mode: ${data.source.mode}
  path_map: ${data.source.path_map}
