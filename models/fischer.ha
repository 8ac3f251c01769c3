// Fischer's timed mutual-exclusion protocol (the UPPAAL demo): N processes share the
// variable id; a process that saw id == 0 writes its own number within k time units,
// waits longer than k, and enters the critical section if id still holds its number.
// Mutual exclusion rests on the timing alone: weaken the entry guard to x >= 0 and two
// processes meet in cs.  Queries: models/fischer.q.
param N = 3
param k = 2

shared int id in 0..N = 0

automaton P(pid in 0..N - 1) {
    clock x = 0

    initial mode A {}

    mode req {
        invariant x <= k
    }

    mode wait {}

    mode cs {}

    edge try: A -> req
        when id == 0
        do x := 0

    edge set: req -> wait
        when x <= k
        do x := 0, id := pid + 1

    edge retry: wait -> req
        when id == 0
        do x := 0

    edge enter: wait -> cs
        when x > k and id == pid + 1

    edge leave: cs -> A
        do id := 0
}

system {
    p: P[N]
    property mutex: (count i in 0..N - 1: p[i].cs) <= 1
}
