"""snake-neat: train a NEAT snake controller in PyBullet, export it to C, run it on a bus."""

__version__ = "0.1.0"
