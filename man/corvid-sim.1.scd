corvid-sim(1)

# NAME

corvid-sim - corvid's simulated robot: experiments, surveys, pictures of a world

# SYNOPSIS

*corvid-sim experiment* [*--world* _FILE_] [*--seeds* _N_] [*--first-seed* _N_] [*--jobs* _N_] [*--quick*|*--full*] *--out* _DIR_

*corvid-sim merge* _OUT_ _DIR_...

*corvid-sim survey* _WORLD_ [*--poses* _N_] [*--seed* _S_] [*--out* _FILE_]

*corvid-sim render* _WORLD_ [*--survey*] [*--cell* _M_] [*--out* _FILE_]

# DESCRIPTION

*experiment* runs the thesis's protocol on the simulated robot: learning
phases, evaluations of each goal, the oracle, and writes results.json,
summary.csv and each seed's log and paths to _DIR_.

*merge* recomputes every aggregate from shards over disjoint seed ranges,
refusing shards that disagree on the world, protocol, survey or version.

*survey* prints each goal's reward over random free standing poses and the
reward of an untrained robot.

*render* draws the world as a PNG, with *--survey* one heat map per goal.

Run *corvid-sim* _COMMAND_ *--help* for every option.

# SEE ALSO

*corvidd*(8), *corvid-train*(1)
