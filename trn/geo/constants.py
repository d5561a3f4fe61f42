"""Lunar constants, SI."""

#: Mean radius of the Moon, m (the IAU 2015 sphere of the LROC/LOLA products and of Robbins 2018).
R_MOON = 1_737_400.0
#: Gravitational parameter of the Moon, m^3/s^2 (4902.800066 km^3/s^2).
GM_MOON = 4.902800066e12
#: Sidereal rotation rate of the Moon, rad/s (27.321661 days).
OMEGA_MOON = 2.661699e-6
#: The Moon's geographic CRS (IAU 2015 sphere, degrees), the CRS trn writes its lunar GeoTIFFs in.
MOON_GEOGRAPHIC = "IAU_2015:30100"
