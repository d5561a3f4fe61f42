# The world's WAC-like shaded mosaic (uint8), built on first use where cameras look.
_target_: trn.world.world_map
world: ${world}
layer: shaded
