"""Files in and out: numeric CSV tables, pose logs, NMEA import, results."""
