corvidctl(1)

# NAME

corvidctl - operate a running corvidd

# SYNOPSIS

*corvidctl* [*--socket* _PATH_] [*--timeout* _SECONDS_] [*--json*] _COMMAND_ [_ARGS_]

# DESCRIPTION

*corvidctl* talks to *corvidd*(8) over its control socket, one JSON object
per line each way. Errors from the daemon are printed and exit 1.

# COMMANDS

*status*
	Mode, goal, loop timing, experience log, training, model, devices, the
	last step.

*goal* _NAME_
	hold_distance, maximize_distances, keep_forward_distance, or the name
	of a taught goal.

*goal teach* _NAME_ [*--frames* _N_]
	Teach a goal where the robot stands: the next _N_ frames (default 5,
	one a period) become an example of it; teaching again adds examples
	(at most 16 a goal, 8 goals). A teaching while the tracks move is
	refused: pause first. Its reward is how near the predicted readings
	come to its nearest example, each sonar weighted by how alike the
	examples read it. The goals live in the state directory's
	taught-goals.bin; a corrupt one is refused at start and kept as
	taught-goals.bin.refused.

*goal list*, *goal forget* _NAME_
	The goals there are, taught ones with their examples and sonar
	weights; and forget one (not the one being pursued).

*mode* _NAME_
	explore, goal, curriculum, paused or manual.

*drive* [*--speed* _S_] [*--keys* _KEYS_]
	Drive by hand from the keyboard: w/s forward and back, a/d turn,
	space stops, +/- change the speed, q leaves. It sets manual mode and
	repeats the command every 0.15 s; corvidd stops the tracks 0.5 s after
	the last one (the dead-man: a dropped SSH session stops the robot). The
	safety governor still has the last word. Leaving pauses corvidd, and a
	restart never comes back in manual mode. *--keys* acts on the keys
	given, one a beat, instead of the keyboard ('.' holds a beat).

*epsilon* _X_
	The exploration probability, 0 to 1.

*arm*, *disarm*
	Let the tracks move, and stop them until the next arm. corvidd starts
	disarmed after a first install, a reboot, an upgrade and any unclean
	stop (status says why); only a restart of an armed robot within one
	boot, or *controller.arm_at_boot* after a clean stop, comes back armed.
	A mode, a resume or a reload never arms.

*pause*, *resume*
	Stop the tracks (the sonars keep reading), and leave pause. A reload
	that changes *controller.mode* during a pause takes effect at the
	resume. Resuming a disarmed robot leaves it disarmed, and says so.
	A pause also clears what the safety governor remembers of the room:
	the robot may be carried or freed by hand while paused.

*forget*
	Clear what the safety governor remembers of the room (held echoes,
	the obstacle memory, the driven trail), from the next step on: for a
	robot held by remembered echoes that no sonar can clear. *status*
	shows *Blocked* while the robot, asked to drive, has not advanced
	(it stood or turned on the spot) with no advance allowed; after 10 s
	the journal says so, and again when it advances.

*train*
	Train now instead of waiting for enough new frames.

*model* [*info*|*rollback*]
	The model in use, or swap back to the previous one.

*model load* _FILE_
	Hand a model file (from *corvid-train fit*) to the daemon. It is checked
	here and again by the daemon: a file of another format version, network
	shape or hidden size is refused for that reason. The daemon then judges
	it on the newest pairs of its log with the gate its own candidates pass
	through and takes it only if it beats the current model. Prints
	"accepted:" or "refused:" with the direction accuracies; exit 1 when
	refused.

*watch*
	A live view of the robot in the terminal.

*dashboard* [*--listen* _ADDR:PORT_] [*--read-only*] [*--world* _FILE_] [*--allow-host* _NAME_]
	Serve the browser dashboard (loopback only unless *--listen-any*). It
	prints its address with a token made at each start (_#token=..._):
	open that one. The page trades the token for a session cookie, which
	opens the page's script, style, configuration and event stream; every
	command also needs the token in its X-Corvid-Token header. Requests
	without them, from another origin, for a Host other than loopback, the
	listen address or an *--allow-host* name, or not JSON are refused. One
	client holds at most 6 connections (its commands are admitted beyond
	that), and a connection idle for 2 s is closed.

*fault* _DEVICE_ _FAULT_ [*--position* _N_] [*--cm* _N_] [*--ms* _N_]
	Simulated robot only: inject a fault (none clears it).

# OPTIONS

*-s*, *--socket* _PATH_
	The control socket (default /run/corvid/control.sock).

*--timeout* _SECONDS_
	How long to wait for the daemon's answer (default 30); a daemon that
	does not answer in time is an error (exit 1), never a hang.

*--json*
	Print the daemon's JSON replies as they are.

# SEE ALSO

*corvidd*(8), *corvid-train*(1)
