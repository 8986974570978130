# No corruption of the network input.
noise_std: 0.0
mosaic_size: 0
mosaic_block: 10
stage: tilted
seed: 0
