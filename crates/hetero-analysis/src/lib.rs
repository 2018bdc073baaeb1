//! Micromechanics analysis of 2D granular packings on plain arrays.
