"""The simulated world and the evolution: PyBullet snake, arena, LiDAR, gait, fitness, NEAT."""
