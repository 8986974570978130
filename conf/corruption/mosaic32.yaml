# Table VIII: one 32×32 px square of the tilted input pixelated with 10 px mosaic cells.
defaults:
  - none
mosaic_size: 32
