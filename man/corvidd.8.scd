corvidd(8)

# NAME

corvidd - the controller daemon of the corvid tracked robot

# SYNOPSIS

*corvidd* [*--config* _FILE_] [*--sim* _WORLD_ [*--time-scale* _X_|max]] [*--arm*] [*--state-dir* _DIR_] [*--socket* _PATH_]

*corvidd* *--check-config* _FILE_

# DESCRIPTION

*corvidd* runs the robot's fixed 0.3 s loop: it fires and reads the eight
SRF02 sonars, plans two steps ahead with the learned forward model and the
safety governor, and drives the Sabertooth. A writer thread appends every
frame to the experience log; an idle-priority thread retrains the model,
and a candidate (trained here or handed over with *corvidctl model load*)
takes over only if it beats the current model's direction accuracy on the
newest pairs of the log, which it was not trained on.

On the robot it runs as the systemd service *corvid*.

Every start is disarmed, tracks stopped and sonars read, until an operator
runs *corvidctl arm*: after a first install, a reboot, an upgrade, and
always after an unclean stop (a crash, a watchdog or OOM kill, a power cut:
the state directory's run-state or /run/corvid/corvidd.boot still says
running). Only a restart of an armed robot within one boot comes back armed
by itself, or *controller.arm_at_boot* (*--arm*) after a clean stop.

# OPTIONS

*-c*, *--config* _FILE_
	The configuration (default /etc/corvid/corvid.toml); see *corvid.toml*(5).

*--check-config* _FILE_
	Validate _FILE_ and print the effective configuration; exit 2 when it is
	invalid, naming file, line and key.

*--sim* _WORLD_
	Run on the simulated robot in the world file _WORLD_ (TOML).

*--time-scale* _X_
	Simulated robot: run _X_ times faster than real time, or *max*.

*--real-motor-driver*
	With *--sim*: drive the motor driver of [devices.serial] instead of the
	simulated one.

*--no-stop-watcher*
	Do not start *corvid-stop*(8) waiting for this corvidd's end. With a
	real motor driver corvidd starts it before anything else, on a pipe
	only corvidd holds: however corvidd ends, the kernel closes the pipe
	and the stop is written within milliseconds, with nothing left to
	start. For tests of what the tracks do without it.

*--arm*
	Arm at start, as *controller.arm_at_boot* = true for this run: never
	after an unclean stop, nor when this run cannot be recorded.

*--omap-i2c*
	With *--sim*: a held bus (*corvidctl fault bus stuck*) blocks each
	transfer 1 s and then fails with EBUSY, as the Overo's mainline
	omap-i2c driver does whatever devices.i2c.timeout_ms asks, instead of
	that timeout.

*--state-dir* _DIR_
	Override logging.state_directory: the experience log, model.bin,
	model.prev.bin.

*--socket* _PATH_
	Override control.socket, the socket *corvidctl*(1) talks to.

*--seed* _N_
	Seed of the simulated robot and of exploration.

*--max-steps* _N_
	Stop after _N_ steps (0: until a signal).

# SIGNALS

*SIGTERM*, *SIGINT*: stop the tracks, drain the log, exit. *SIGHUP*: reload
the configuration (only keys marked runtime).

# EXIT STATUS

0 on a clean stop, 1 on a fatal error (the tracks are stopped first), 2 on
an invalid configuration.

# FILES

/etc/corvid/corvid.toml, /var/lib/corvid/experience/, /var/lib/corvid/model.bin,
/run/corvid/control.sock

# SEE ALSO

*corvidctl*(1), *corvid-train*(1), *corvid-log*(1), *corvid.toml*(5), *srf02-tool*(8)
