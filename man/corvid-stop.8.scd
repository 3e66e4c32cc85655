corvid-stop(8)

# NAME

corvid-stop - stop the corvid robot's tracks, whatever became of corvidd

# SYNOPSIS

*corvid-stop* [*--config* _FILE_] [*--within-ms* _MS_] [*--watch-fd* _FD_]

# DESCRIPTION

The corvid unit runs *corvid-stop* as its *ExecStopPost=*, after every end
of *corvidd*(8): a clean stop, a crash, *SIGKILL*, the OOM killer or a
watchdog kill. It reads the same configuration, opens the motor driver's
port named by *devices.serial.port* and writes the stop for the wiring the
file describes: packetized serial (both motors forward at 0), mixed mode
(drive and turn at 0), simplified serial (byte 0), and on a v1 unit
(*devices.serial.autobaud*) the autobaud byte 0xAA first, since a unit that
lost power hears nothing before it. The serial timeout is set again on the
way.

*corvidd*(8) also starts it at its own start (*--watch-fd*), waiting for
corvidd's end: that one writes the stop within milliseconds of any death,
while systemd takes a while to start the *ExecStopPost=* one (880 ms in
the robot VM, most of it setting up the unit's sandbox).

The port is locked while it writes, as corvidd locks it: a program still
holding it is retried for *--within-ms* (800 by default) and then named.

# OPTIONS

*-c*, *--config* _FILE_
	The configuration (default /etc/corvid/corvid.toml).

*--within-ms* _MS_
	How long to keep trying to open a port that is held or missing.

*--watch-fd* _FD_
	First wait until every writer of descriptor _FD_ has closed it (a pipe
	corvidd holds): SIGTERM, SIGINT, SIGHUP, SIGABRT and SIGQUIT (what systemd sends the whole unit) are ignored meanwhile, and
	memory is locked so that nothing is paged in when the stop is due.

# EXIT STATUS

0 when the stop was written; 1 when the port could not be opened or
written (the tracks are then left to the motor driver's own timeout); 2
for a configuration that does not load.

# SEE ALSO

*corvidd*(8), *corvid.toml*(5)
