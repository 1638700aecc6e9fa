"""Retargeting: planar angles <-> Pepper's arm joints, planar and 3D (imports `files` and `robot`)."""
