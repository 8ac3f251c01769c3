// Leader and follower exchanging their roles while they carry an object together: the
// leadership exchange of Chaimowicz, Sugar, Kumar and Campos, "An architecture for
// tightly coupled multi-robot cooperation" (ICRA 2001), reference [4] of the
// role-assignment paper.
//
// Two robots carry one object along a corridor of length L.  The leader plans the path
// and drives the object; the follower complies.  When an unexpected event blocks the
// leader (in [4], an obstacle it cannot see past) it asks the follower to take the
// lead, and the two exchange their roles in one synchronised step over the channel
// swap: the edges of kind exchange, dotted in the diagrams.  When the object reaches
// the end of the corridor, the leader tells the follower over done and both stop.
param L = 20.0
param speed = 1.0
// Choice: the leader is blocked after a random time in blocked_min..blocked_max of
// leading; the paper gives no figures.
param blocked_min = 2.0
param blocked_max = 6.0

// Where the object is: only the leader's mode gives it a flow.
shared continuous pos in [0, L] = 0.0

channel swap
channel done

automaton Robot(id in 0..1) {
    clock c = 0
    // How long this robot leads before it is blocked.
    discrete real lead_for = uniform(blocked_min, blocked_max)

    // Robot 0 starts as the leader: each robot keeps the one start edge whose guard
    // holds for its id (the product drops the other, constant false).
    initial urgent mode Start {}

    mode Leader {
        flow pos' = speed
        invariant c <= lead_for and pos <= L
    }

    mode Follower {}

    final mode Stop {}

    edge Start -> Leader
        when id == 0
        do c := 0
        kind allocation

    edge Start -> Follower
        when id == 1
        kind allocation

    edge handover: Leader -> Follower
        when c >= lead_for and pos < L
        on swap!
        kind exchange

    edge takeover: Follower -> Leader
        on swap?
        do c := 0, lead_for := uniform(blocked_min, blocked_max)
        kind exchange

    edge arrive: Leader -> Stop
        when pos >= L
        on done!
        priority 1

    edge Follower -> Stop
        on done?
}

system {
    robots: Robot[2]
    goal: robots[0].Stop and robots[1].Stop
}
