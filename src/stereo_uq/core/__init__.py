"""Layer 1, core: validators, batched Cholesky, numerical derivatives, process start-up and performance."""
