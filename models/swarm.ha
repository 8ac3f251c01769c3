// A swarm of N robots random-walking in the box [0, W] x [0, W]: straight legs at a
// constant speed, reflected at the walls, and a new random heading every turn_period
// time units.  Every guard is a clock or a wall crossing of a straight leg, so the
// simulator finds each event in closed form; used for the scaling measurements of
// docs/performance.md (hyauto simulate models/swarm.ha --t-end 100 --param N=40).
param N = 10
param W = 100.0
param speed = 1.0
param turn_period = 5.0

automaton Robot(id in 0..N - 1) {
    continuous x in [0, W] = uniform(0, W)
    continuous y in [0, W] = uniform(0, W)
    // No flow: the heading only changes at a turn or a bounce.
    continuous heading = uniform(0, 2 * pi)
    // A random phase, so that the robots do not all turn at the same instants.
    clock c = uniform(0, turn_period)

    initial mode Walk {
        flow x' = speed * cos(heading), y' = speed * sin(heading)
        invariant c <= turn_period and x >= 0 and x <= W and y >= 0 and y <= W
    }

    edge turn: Walk -> Walk
        when c >= turn_period
        do heading := uniform(0, 2 * pi), c := 0

    // A wall reflects the heading: x' changes sign at the left and right walls...
    edge wall_x: Walk -> Walk
        when x <= 0 and cos(heading) < 0 or x >= W and cos(heading) > 0
        do heading := pi - heading

    // ... and y' at the bottom and top walls.
    edge wall_y: Walk -> Walk
        when y <= 0 and sin(heading) < 0 or y >= W and sin(heading) > 0
        do heading := -heading
}

system {
    robots: Robot[N]
}
