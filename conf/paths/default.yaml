# Where runs go. Interpolate only paths and tags.
root_dir: ${oc.env:PROJECT_ROOT,.}
data_dir: ${paths.root_dir}/data
log_dir: ${paths.root_dir}/outputs   # every run directory lies below it, whatever the working directory
output_dir: ${hydra:runtime.output_dir}
