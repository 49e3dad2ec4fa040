//! File formats: `.npy` arrays, PNG images and phase patterns, MPI directories.
