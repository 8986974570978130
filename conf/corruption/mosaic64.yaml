# Table VIII: one 64×64 px square of the tilted input pixelated with 10 px mosaic cells.
defaults:
  - none
mosaic_size: 64
