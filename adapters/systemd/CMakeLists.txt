# sd_notify adapter: see the systemd helper.
