"""The simulated world: the snake, the arena, the LiDAR, the gait, collisions, the paper's
fitness, the gymnasium environment and episodes. Evolution (snakeneat.train) and the bus
harness (snakeneat.hil_sim) both run on it; it imports neither."""
