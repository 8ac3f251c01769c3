// Gambler's ruin: a walk from `start` that steps +1 with probability p and -1 otherwise,
// one step per time unit, absorbed at 0 (ruin) and at `target` (win).
// With r = (1 - p) / p: P(win) = (1 - r^start) / (1 - r^target) (p != 1/2), start / target (p = 1/2).
// For p = 0.4, start = 3, target = 6: r = 1.5, P(win) = (1 - 3.375) / (1 - 11.390625) = 0.228571...
// (exactly 16/70 = 8/35).  The walk ends by absorption with probability 1.
param p = 0.4, start = 3, target = 6
shared int money in 0..target = start

automaton Gambler {
    clock c = 0
    initial mode Play { invariant c <= 1 }
    final mode Won {}
    final mode Ruined {}

    edge bet: Play -> Play when c >= 1 and money > 0 and money < target
        do money := money + (if uniform(0, 1) < p then 1 else -1), c := 0
    edge win: Play -> Won when money >= target
    edge ruin: Play -> Ruined when money <= 0
}

system {
    g: Gambler()
    property won: g.Won
}
