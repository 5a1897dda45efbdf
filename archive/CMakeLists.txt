# Run archives: the one place that knows the HDF5 layout.
