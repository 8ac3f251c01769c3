// Dining philosophers without deadlock: models/dining_philosophers.ha, except that
// the last philosopher takes its right fork (fork 0) first and its left fork second.
// Then every philosopher takes the lower-numbered of its two forks first; a cycle of
// philosophers each waiting for its neighbour's fork would need one of them to hold a
// higher-numbered fork while waiting for a lower one, which nobody does, so the table
// never deadlocks.
//
// Forks are automata with binary channels take[f] and put[f], as in
// dining_philosophers.ha: the product that `hyauto compose` builds is then the exact
// state graph, and every one of its modes has an outgoing edge.
param N = 5
// Timing as in dining_philosophers.ha.
param think_min = 0.5
param think_max = 2.0
param eat = 1.0
param reach = 1.0

channel take[N]
channel put[N]

fun left(i) = i
fun right(i) = (i + 1) % N
// The fork a philosopher takes first and the one it takes second.
fun first(i) = if i == N - 1 then right(i) else left(i)
fun second(i) = if i == N - 1 then left(i) else right(i)

automaton Philosopher(id in 0..N - 1) {
    clock t = 0
    discrete real wait = uniform(think_min, think_max)

    initial mode Think {}

    // Holding its first fork, waiting for the second one.
    mode HasFirst {}

    // Eats for eat time units: edges fire as soon as their guard holds, so no
    // invariant is needed to make it stop.
    mode Eat {}

    // The first fork is back on the table, the second one not yet.
    mode HasSecond {}

    edge Think -> HasFirst
        when t >= wait
        on take[first(id)]!
        do t := 0

    edge HasFirst -> Eat
        when t >= reach
        on take[second(id)]!
        do t := 0

    edge Eat -> HasSecond
        when t >= eat
        on put[first(id)]!

    edge HasSecond -> Think
        on put[second(id)]!
        do t := 0, wait := uniform(think_min, think_max)
}

automaton Fork(id in 0..N - 1) {
    initial mode Free {}

    mode Taken {}

    edge Free -> Taken
        on take[id]?

    edge Taken -> Free
        on put[id]?
}

system {
    phil: Philosopher[N]
    fork: Fork[N]
}
