# hw: real-rig drivers (UVC/V4L2 cameras, MPU-9150, laser rangefinder, VLP-16) and the recorder.
# No driver has landed yet; see hw/README.md. The folder is kept so the layering is visible.
