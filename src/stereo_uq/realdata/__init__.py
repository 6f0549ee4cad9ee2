"""Layer 6, real data: stereo pairs with ground truth (PFM, Middlebury), the sparse matcher, real error statistics
and the real-data stages."""
