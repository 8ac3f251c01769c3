// Dining philosophers (Dijkstra): N philosophers sit around a table with a fork
// between each two neighbours.  Philosopher i thinks, takes fork i (its left), then
// fork i + 1 (its right, modulo N), eats, and puts both back.  When every philosopher
// holds its left fork, nobody can take a right one: the table deadlocks.
// models/dining_philosophers_ordered.ha breaks the cycle.
//
// Forks are automata, not shared bools: a fork is Free or Taken, and a philosopher
// takes it over the binary channel take[f] (the fork has a receive edge only while
// Free) and puts it back over put[f].  The state of the table is then the tuple of
// modes alone, so the product that `hyauto compose` builds is the exact discrete
// state graph: its product mode without outgoing edges is the deadlock
// (all HasLeft, all Taken).
param N = 5
// Choice: a philosopher thinks for a random time in think_min..think_max, needs reach
// time units to reach for its second fork, and eats for eat time units.
param think_min = 0.5
param think_max = 2.0
param eat = 1.0
param reach = 1.0

channel take[N]
channel put[N]

fun left(i) = i
fun right(i) = (i + 1) % N

automaton Philosopher(id in 0..N - 1) {
    clock t = 0
    discrete real wait = uniform(think_min, think_max)

    initial mode Think {}

    // Holding the left fork, waiting for the right one for as long as it takes.
    mode HasLeft {}

    // Eats for eat time units: edges fire as soon as their guard holds, so no
    // invariant is needed to make it stop.
    mode Eat {}

    // The left fork is back on the table, the right one not yet.
    mode HasRight {}

    edge Think -> HasLeft
        when t >= wait
        on take[left(id)]!
        do t := 0

    edge HasLeft -> Eat
        when t >= reach
        on take[right(id)]!
        do t := 0

    edge Eat -> HasRight
        when t >= eat
        on put[left(id)]!

    edge HasRight -> Think
        on put[right(id)]!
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
