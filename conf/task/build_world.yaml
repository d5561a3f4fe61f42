# Build the world's tiles and draw patches beside their labels.
_target_: trn.tasks.build_world.run
_partial_: true
tiles: all  # or `none`: only the inputs, the catalog and the figure's tiles
figure: ${paths.root_dir}/experiments/world/patches.png
places:  # lat, lon, title
  - [9.62, -20.08, "Copernicus (9.6N 20.1W)"]
  - [-20.0, 150.0, "highlands, 20S"]
  - [25.0, 10.0, "mare, 25N"]
  - [-55.0, -60.0, "55S"]
  - [75.0, 40.0, "75N"]
elevations: [10.0, 35.0]
