corvid-train(1)

# NAME

corvid-train - train and evaluate corvid forward models from experience logs

# SYNOPSIS

*corvid-train fit* *--log* _DIR_ *--out* _FILE_ [_OPTIONS_]

*corvid-train eval* *--model* _FILE_ *--log* _DIR_

*corvid-train export* *--log* _DIR_ *--csv* _FILE_

# DESCRIPTION

*fit* filters a log as the thesis did (runs split where a step is outside
250-350 ms, duplicates, failed sonars, evaluation frames, short runs),
trains with model selection (2, 4, ..., 16 hidden units, three restarts,
iRPROP+) and writes the best model atomically. The newest
*--hold-out-newest* pairs are never trained on, so that the robot's gate,
which judges a model sent back with *corvidctl model load* on its newest
pairs, judges it on pairs it never saw.

*eval* prints a model's direction accuracy and RMSE on a log. *export*
writes the same CSV as *corvid-log export --csv*.

# OPTIONS

*--hidden* auto|_N_
	Hidden units, or auto for the selection.

*--restarts* _N_, *--seed* _N_, *--max-iterations* _N_
	Trainings per size, the seed, the RPROP iterations per training.

*--criterion* direction|mse
	The validation criterion.

*--validation-fraction* _X_
	Share of the pairs held out for validation (0.5).

*--hold-out-newest* _N_
	Newest pairs left out of training (300, the shipped learning.verify_pairs).

*--jobs* _N_
	(fit) The selection's trainings run N at a time, one a thread (1). The
	model is the same on any number of threads; on a workstation's cores it
	comes sooner.

*--min-step-ms*, *--max-step-ms*, *--min-run*
	The filter's limits.

*--change-inputs*
	(fit) Beyond the thesis: the model also reads each sonar's change since
	the last frame, x10 and clamped, and is written as model file version 3.
	*eval* reads the inputs the model's file records.

*--history-frames* _N_
	(fit) Beyond the thesis: the frames of history the model reads, 2 (the
	thesis's) or 3 (S(t-2) and M(t-2) too); 3 is written as model file
	version 3. A run's first pair sees its oldest frame twice.

*--from* _MODEL_
	(fit) Beyond the thesis: retrain the file's (first) network from its
	weights at its size, one training instead of the selection, as corvidd
	does with learning.warm_start_pairs. Its inputs are the file's; not
	with *--hidden*, *--restarts*, *--change-inputs* or *--history-frames*.

# EXIT STATUS

0 on success, 1 with one message on any error (nothing is overwritten), 2
for a bad command line.

# SEE ALSO

*corvid-log*(1), *corvidctl*(1), *corvidd*(8)
