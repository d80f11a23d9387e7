"""What each command is, in its --help: one example and one description a command."""

EXAMPLES = {
    "approx": "bounding approx --kt 500 --phi 1.5708",
    "orbit": "bounding orbit --kt 500 --energy 300",
    "thresholds": "bounding thresholds --J 0.2",
    "family": "bounding family --n 1 --energy 300 --kt-min 20 --kt-max 1000 --points 50",
    "gait": "bounding gait --kt 250 --E0 300 --xdot 1.0 --thetadot -0.4",
    "gait-family": "bounding gait-family --kt-min 50 --kt-max 600 --points 12 --E0 300 --xdot 0 --thetadot 0",
    "figures": "bounding figures --out figures --only 4 7",
    "atlas": "bounding atlas --model flexible --n 1 --energy 200:400:21 --kt 20:1000:41 --store atlas.zarr --json",
    "atlas-plot": "bounding atlas-plot atlas.zarr --out figures",
    "export-c": "bounding export-c --model gait --out controller/",
    "optimize": "bounding optimize --model gait --objective peak_grf --vary kt --bounds kt=50:1000 --E0 300 --xdot 1.0 "
                "--thetadot -0.4 --json",
    "plot": "bounding plot gait --kt 250 --E0 300 --xdot 1.0 --thetadot -0.4 --out gait.png",
    "control": "bounding control --kt 250 --E0 300 --xdot 0.5 --thetadot -0.2 --json",
    "animate": "bounding animate gait --kt 250 --E0 300 --xdot 1.0 --thetadot -0.4 --out gait.gif",
    "curves": "bounding curves --model flexible --n 2 --over kt,E0 --kt 100:1000 --E0 250:450 --json",
}
DESCRIPTIONS = {
    "approx": "The approximate periodic solution (17) of the linearized flexible body model for (k_t, n, phi), "
              "with its energy (18), apex height (19), impulse (20) and Gamma (24). Closed form: instant.",
    "orbit": "A periodic orbit of the nonlinear flexible body model (1)-(3) at (k_t, n), picked by one anchor: "
             "the phase phi (9b), the energy, the apex height or the period. Solved by Newton on the derived "
             "shooting residual, confirmed by an event-located simulation, with its Floquet multipliers.",
    "thresholds": "The thresholds phi_E (22) and phi_Gamma (25) of the approximate solution.",
    "family": "Nonlinear orbits along a k_t grid at fixed energy (Fig. 4), traced by pseudo-arclength "
              "continuation; with --special-points the folds, Floquet crossings, grazing and branch ends.",
    "gait": "A periodic bounding gait of the planar spring-leg model (Sec. IV-C) at k_t, from the apex "
            "energy E0, forward speed and pitch rate: period, touchdown angles, duty factors, per-leg impulses "
            "and peak ground reaction forces, Floquet multipliers.",
    "gait-family": "Periodic gaits along a k_t grid (Fig. 7), traced by continuation from one gait.",
    "figures": "Figs. 2-7 of the paper, Fig. 8 (fore/hind asymmetry) and the atlas Fig. A1 as PNG, each with "
               "the CSV of its numbers, written atomically into --out.",
    "atlas": "A design atlas: periodic orbits (flexible) or gaits (gait) over a grid of axes, one continuation "
             "line along k_t per task, computed on Dask (an embedded LocalCluster, or --scheduler) and written "
             "line by line into a Zarr store that xarray.open_zarr reads. Rerun the same command to complete an "
             "interrupted atlas: only missing lines are computed. Axes are A:B:K (k_t log-spaced, the others "
             "linear) or one value.",
    "export-c": "The derived functions of one model (dynamics M(q), f(q, qdot), guards, impact maps, GRF, "
                "energy, ...) as self-contained C (C99 and libm) with a header and a README, the parameters "
                "an argument and every output dense, for embedding in a robot controller.",
    "optimize": "The design that minimises a gait's peak GRF (the larger leg's) or its vertical impulse at fixed E0, "
                "speed and pitch rate: k_t and / or k_leg within bounds and within the gait branch, by SLSQP with "
                "exact gradients from the implicit function theorem on the shooting system, started from the best "
                "points of a scan along the branch; with the active bounds and constraints and the KKT residual.",
    "plot": "A gait's own picture over one cycle from the apex: COM height, pitches and spine bend with the phases "
            "shaded, both legs' GRF (magnitude and vertical) with the located peaks; the trajectory behind it as "
            "CSV beside the PNG.",
    "control": "A stride-to-stride controller of a gait: the apex-to-apex map linearised in the apex state and "
               "the touchdown angles (AD through the stride), a discrete LQR on the energy level set (the "
               "conservative model keeps its energy whatever the angles), the open- and closed-loop "
               "multipliers, and closed-loop event-located simulations of 50 strides from perturbed apex states "
               "in each direction of the level: the largest perturbation that still converges (a basin estimate).",
    "animate": "A gait over a few strides of the event-located simulation as an animation: the two bodies and the "
               "joint, the spring legs, the ground, the GRF as arrows to scale in stance, the phase and the time; "
               "a GIF by Matplotlib's Pillow writer, or MP4 where ffmpeg is present.",
    "curves": "Where the k_t families change, as curves over (k_t, E0) or (k_t, xdot): each kind of special point "
              "the families locate (fold, branch end, grazing, Floquet multiplier at +1 or -1) continued in the "
              "second parameter by a minimally augmented shooting system, seeded from the special points of "
              "families at a few of its values, with the cusps and turns on the way and where each curve leaves "
              "the box. The flexible body model, and the bounding gait model with either body.",
    "atlas-plot": "Heat maps of an atlas store over k_t and its other axis (the first value of any further "
                  "axes): impulse relative to the rigid body, peak GRF (gait), largest Floquet modulus; no "
                  "admissible orbit shaded, special points on top.",
}
