"""The PyBullet world: physics, camera and heightmaps, object sets, scenes."""
