# daemon settings: owned by the settings helper
