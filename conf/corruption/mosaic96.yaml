# Table VIII: one 96×96 px square of the tilted input pixelated with 10 px mosaic cells.
defaults:
  - none
mosaic_size: 96
