// A race of two uniform delays: a finishes after U(0, 1), b after U(0, 2).
// P(a finishes first) = P(U(0,1) < U(0,2)) = integral over u in [0,1] of (1 - u/2) = 3/4.
// Query: Pr[<=3](<> a.Done and b.Run) = 0.75 (every run is over by t = 2).
automaton Racer(hi = 1.0) {
    clock c = 0
    discrete real d = uniform(0, hi)

    initial mode Run { invariant c <= d }
    final mode Done {}

    edge finish: Run -> Done when c >= d
}

system {
    a: Racer(1.0)
    b: Racer(2.0)
    property a_first: a.Done and b.Run
}
