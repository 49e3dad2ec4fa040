//! Image and field metrics: PSNR, SSIM, speckle contrast, relative L2, wrapped phase error.
