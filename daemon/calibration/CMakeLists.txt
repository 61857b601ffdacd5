# calibration manager: owned by the calibration helper
