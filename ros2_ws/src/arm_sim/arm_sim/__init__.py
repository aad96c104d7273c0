"""arm_sim: the plant (analytic DC-motor joints, PyBullet multibody) and its disturbances."""
