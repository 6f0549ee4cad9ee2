"""Layer 4, ground truth: the seeded block loop, block statistics, Monte Carlo moments, variance reduction,
the quadrature reference, the exact density, Monte Carlo settings and scenario seeding."""
