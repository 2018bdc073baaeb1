//! 2D disk DEM engine.
