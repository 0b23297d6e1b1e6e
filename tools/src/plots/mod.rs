//! PNG plots (plotters) in the manner of the paper's figures.
