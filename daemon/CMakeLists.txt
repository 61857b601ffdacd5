# startrackd
