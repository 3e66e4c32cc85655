corvid-log(1)

# NAME

corvid-log - a robot's experience log in CSV and MCAP, summarised, checked and drawn

# SYNOPSIS

*corvid-log export* _LOG_ *--csv* _FILE_|*--mcap* _FILE_ [*--model* _FILE_]

*corvid-log summary* _LOG_

*corvid-log verify* _LOG_

*corvid-log plot* _LOG_ *--out* _DIR_ [*--model* _FILE_]

# DESCRIPTION

_LOG_ is an experience log directory, as *scripts/pull-log* copies it off
the robot. The log keeps no predictions: they are recomputed with *--model*,
by default _LOG_/model.bin (the robot's model, pulled with the log), which
may be newer than the model in force when a frame was recorded.

*export --csv* writes one row per frame: time_s, timestamp_ms, step, mode,
goal, action, explored, forward, turn, then d0_m, status0 ... d7_m,
status7, reward, predicted_reward, predicted_d0_m ... predicted_d7_m
(empty without a model). It opens in pandas and PlotJuggler as it is.

*export --mcap* writes an MCAP file (the log format of ROS 2 and Foxglove
Studio) with JSON messages and JSON schemas on three channels:
/corvid/frame (the row above), /corvid/sonar (each sonar's range, status,
mount position, angle counter-clockwise from forward and field of view) and
/corvid/prediction (predicted next distances, with a model). No summary
section or chunks: readers scan it.

*summary* prints frames, time span, runs after the training filter with its
counts, goals and modes seen, and the sonar faults seen.

*verify* checks every record's CRC; exit 1 if any fails.

*plot* writes _DIR_/frames.csv and three PNGs: ranges-motors.png,
prediction.png (predicted against measured change per sonar) and
status-share.png; it needs python3-matplotlib.

# EXIT STATUS

0 on success, 1 with one message on any error, 2 for a bad command line.

# SEE ALSO

*corvid-train*(1), *corvidctl*(1)
