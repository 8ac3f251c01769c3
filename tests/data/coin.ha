// One draw per run: a run completes at t = 1 when the draw is above tau, else it
// deadlocks at t = 1 (hand-checked: nothing else can move).
param tau = 0.5
automaton A {
    clock c = 0
    discrete real d = uniform(0, 1)
    initial mode S { invariant c <= 1 }
    final mode Won {}
    mode Lost {}
    edge S -> Won when c >= 1 and d > tau
    edge S -> Lost when c >= 1 and d <= tau
}
system { a: A() }
