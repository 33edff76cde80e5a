"""snake-neat: train a NEAT snake controller in PyBullet, export it to C, run it on a bus."""

__version__ = "0.1.0"

# The controller the main job runs and firmware/generated carries (firmware/Makefile's MODEL
# says the same; tests/test_firmware_mcu.py checks it), relative to the repository root.
SHIPPED_MODEL = "models/nav/best.pkl"
