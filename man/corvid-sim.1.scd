corvid-sim(1)

# NAME

corvid-sim - corvid's simulated robot: experiments, surveys, pictures of a world

# SYNOPSIS

*corvid-sim experiment* [*--world* _FILE_] [*--seeds* _N_] [*--first-seed* _N_] [*--jobs* _N_] [*--quick*] [*--restarts* _N_] [*--no-generalization*] [*--lifetime*] [*--homing* _N_] [*--learner* _NAME_|*--compare* _A_,_B_,...] *--out* _DIR_

*corvid-sim merge* _OUT_ _DIR_...

*corvid-sim compare* _OUT_ _DIR_...

*corvid-sim faults* _WORLD_ [*--steps* _N_] [*--trials* _N_] [*--seed* _S_] [*--out* _FILE_]

*corvid-sim survey* _WORLD_ [*--poses* _N_] [*--seed* _S_] [*--out* _FILE_]

*corvid-sim render* _WORLD_ [*--survey*] [*--teach* _X_,_Y_,_DEG_] [*--cell* _M_] [*--out* _FILE_]

# DESCRIPTION

*experiment* runs the thesis's protocol on the simulated robot: learning
phases, evaluations of each goal, the oracle, and writes results.json,
summary.csv and each seed's log and paths to _DIR_. *--lifetime* adds two
phases, at 20000 and 50000 exploration steps. *--jobs* _N_ threads run
the seeds in parallel, and what is left over once every seed has one
runs each seed's model selections: *--seeds 1 --jobs 2* trains one seed's
networks two at a time. The figures are the same on any number of
threads; only the wall time changes. *--homing* _N_ teaches each seed a
place at a random pose and, after every phase, homes to it from _N_
random starts for *--homing-steps* steps, beside a random walk and the
oracle from the same starts; nothing else the run measures changes.
*--teach-programmed* _N_ teaches each of the three goals by _N_ examples
(the test log's frames where its programmed reward is highest, 3 s
apart) and after every phase pursues the taught goal and the programmed
one from the same start, both scored on the programmed reward, beside a
random walk from there: the share of the programmed gain that showing
keeps. It too changes nothing else.

*--learner* _NAME_ runs another learner than the thesis's: options joined
by *+*, such as *progress*, *disagreement*, *ensemble=5*, *risk=1*,
*depth=3*, *weights=1:2:3:4*, *faults*, *permute*, *irprop-* (every
training with iRPROP-), *change-inputs* (the model also reads each sonar's
change since the last frame), *three-frames* (the model also reads the
frame before the last two), *hidden-max=32* (model selection grows past
its grid's largest size while that size wins), *huber=0.02* and *l1*
(the Huber or the absolute loss instead of the squared error),
*skip-no-echo* (changes to or from no echo count for nothing in the loss),
*warm-start=400* (once the model in use was chosen on that many pairs,
retrain it from its weights instead of selecting anew) (the help of
*corvid-sim experiment* lists them). *--compare* _A_,_B_,... runs several on the same seeds
into _DIR_/_learner_/ and writes one table, _DIR_/compare.md and
compare.json, marking every figure whose seed-by-seed difference from the
first learner's has its 95 % interval wholly above or below 0; the
oracles run with the first learner only, and the table takes their rows
and the direction ceilings from it.

*compare* makes that table again from earlier experiments' directories,
each named by the learner it ran; they must share the world and the seeds.

*faults* measures the residual sensor-fault detection: false alarms on a
long fault-free run and the detection delay of a frozen reading, swapped
wires and an offset.

*merge* recomputes every aggregate from shards over disjoint seed ranges,
refusing shards that disagree on the world, protocol, survey or version.

*survey* prints each goal's reward over random free standing poses and the
reward of an untrained robot.

The simulated sonars follow the thesis's model: a flat face echoes only
within *--specular-deg* of a sonar's axis, and a polygon's corner echoes,
from any angle, out to *--edge-range-m* metres (default 0.5; 0 is the
thesis's model; see the worlds' README). Where a real room and real
chips part from it: *--beam-deg* (the beam's opening; the governor
assumes 40), *--edge-sensitivity* (a target at the beam's edge heard out
to that share of its range on the axis), *--thin-range-scale*,
*--inside-minimum-cm* (an echo inside the minimum answered as a valid
reading), *--multipath* (the share of rangings in which a silent face
gives a valid reading at twice its distance) and *--dropout-burst*
(dropouts in runs); the tracks part from their commands with
*--turn-rate-scale*, *--dead-zone*, *--left-track-gain* and
*--right-track-gain*, and *--envelope* draws all of them for each seed
from the ranges the worlds' README gives. A world file's *[sonar]* and
*[tracks]* tables take the same settings (*beam_deg* for *--beam-deg*);
a flag given wins over the file. Each is written into results.json's
protocol when not nominal.

*render* draws the world as a PNG, with *--survey* one heat map per goal;
*--teach* _X_,_Y_,_DEG_ teaches a place there and adds its reward map, and
prints the share of the room that sounds like home.

Run *corvid-sim* _COMMAND_ *--help* for every option.

# SEE ALSO

*corvidd*(8), *corvid-train*(1)
