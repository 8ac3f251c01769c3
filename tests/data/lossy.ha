// A sender retries a message over a channel that loses each copy with probability q,
// one attempt per time unit (the first at t = 1).  The number of attempts until one gets
// through is geometric: P(delivered within n attempts) = 1 - q^n, and the mean number of
// attempts is 1 / (1 - q).
// For q = 0.5: P(delivered by t = 3.5, within 3 attempts) = 7/8 = 0.875; E[attempts] = 2.
param q = 0.5
shared int attempts = 0
shared bool lost = false

automaton Sender {
    clock c = 0
    initial mode Send { invariant c <= 1 }
    urgent mode Check {}
    final mode Delivered {}

    edge send: Send -> Check when c >= 1 do lost := uniform(0, 1) < q, attempts := attempts + 1
    edge retry: Check -> Send when lost do c := 0
    edge through: Check -> Delivered when not lost
}

system {
    s: Sender()
    property delivered: s.Delivered
}
