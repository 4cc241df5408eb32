"""The sidescan survey simulator: terrain, survey tracks, sonar image formation, file output."""
