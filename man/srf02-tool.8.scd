srf02-tool(8)

# NAME

srf02-tool - find, read and readdress SRF02 sonars on an I2C bus

# SYNOPSIS

*srf02-tool* [*--bus* _DEV_] *scan*

*srf02-tool* [*--bus* _DEV_] *read* _ADDRESS_ [*--count* _N_]

*srf02-tool* [*--bus* _DEV_] *set-address* _FROM_ _TO_ [*--yes*]

# DESCRIPTION

*scan* lists every SRF02 that answers, with its revision and one reading.
*read* ranges one sonar _N_ times. *set-address* gives a sonar a new
address; it refuses unless exactly one sonar answers (the change sequence
reaches every sonar at that address), asks before it writes, and says
whether it read an address as 7-bit or 8-bit. Every SRF02 leaves the
factory at 7-bit 0x70 (8-bit 0xE0).

# OPTIONS

*--bus* _DEV_
	The I2C bus device (default /dev/i2c-3).

*--json*
	Machine-readable output.

# EXIT STATUS

0 on success; 1 with a message naming the bus or the address (no
permission: add the user to the i2c group).

# SEE ALSO

*corvidd*(8)
