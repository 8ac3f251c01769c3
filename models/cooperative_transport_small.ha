// A small instance of the cooperative-transport study (Chaimowicz, Campos, Kumar:
// "Dynamic Role Assignment for Cooperative Robots") that `hyauto deadlock` decides.
//
// 3 robots, 2 objects with fixed {k, v}.  The formulation is time-abstract and
// discrete: positions and motion are left out, so an explorer may find any object that
// nobody leads at any time (sensing is a nondeterministic choice), and the distance term
// of the utility is a fixed number per robot and object.  What stays is the role logic
// of the paper: leaders broadcast offers until enough robots are committed; a robot takes
// an offered role when the utility gain mu_new - mu_cur exceeds tau (an explorer has
// utility 0); the leader recruits the volunteers of highest utility; a leader with no
// other committed robot may leave its object for a better offer.
//
// With a large tau nobody volunteers: leaders offer for ever while the goal is never
// reached (the paper's deadlock: "the robots keep waiting indefinitely"), which
// `hyauto deadlock` reports as non-progress.  Sweep it:
//     hyauto deadlock models/cooperative_transport_small.ha --param tau=0:5:0.5
// (Nothing here takes time, so `hyauto simulate` on it may end `zeno`: leaders that
// offer again and again at t = 0.  Simulate models/cooperative_transport.ha instead.)

const N = 3
const M = 2

param tau = 1.0

// Object j needs k[j] robots and is worth v[j].
shared int k[M] in 2..3 = {2, 2}
shared int v[M] in 1..5 = {3, 2}
// The robot leading each object (-1: none), the robots committed to it (leader and
// approachers) and the robots attached to it (the leader counts as attached).
shared int leader[M] in -1..N - 1 = -1
shared int committed[M] in 0..N = 0
shared int attached[M] in 0..N = 0
shared bool delivered[M] = false

broadcast channel offer[M]

// Choice: the distance term 1 / f(d) of the utility, fixed per robot and object.
fun near(i, j) = 1 / (2 + (i + j) % 2)
// The paper's utility v^2 / (k_w + 1) + 1 / f(d), with k_w the robots still awaited.
fun mu(i, j) = v[j] ^ 2 / (k[j] - attached[j] + 1) + near(i, j)

automaton Robot(id in 0..N - 1) {
    discrete int target in -1..M - 1 = -1

    initial mode Explore {}

    mode AttachLead {}

    mode Approach {}

    mode Attach {}

    mode Transport {}

    // Allocation: an explorer finds an object nobody leads and becomes its leader.
    edge find: Explore -> AttachLead
        select j in 0..M - 1
        when leader[j] == -1 and not delivered[j]
        do target := j, leader[j] := id, committed[j] := committed[j] + 1, attached[j] := attached[j] + 1
        kind allocation

    // The leader offers the roles of its object, again and again, until enough robots
    // are committed.
    edge offer: AttachLead -> AttachLead
        when committed[target] < k[target]
        on offer[target]!

    // Reallocation: an explorer (utility 0) volunteers when the offered role's utility
    // exceeds tau; the guard on committed, re-evaluated receiver after receiver in
    // priority order, recruits the volunteers of highest utility and no more.
    edge volunteer: Explore -> Approach
        select j in 0..M - 1
        when committed[j] < k[j] and mu(id, j) > tau
        on offer[j]?
        do target := j, committed[j] := committed[j] + 1
        priority mu(id, j)
        kind reallocation

    // Reallocation: a leader with no other committed robot leaves its object for a
    // better offer; the object is free again for any explorer.
    edge defect: AttachLead -> Approach
        select j in 0..M - 1
        when j != target and committed[target] == 1 and committed[j] < k[j] and mu(id, j) - mu(id, target) > tau
        on offer[j]?
        do leader[target] := -1, committed[target] := 0, attached[target] := 0, target := j, committed[j] := committed[j] + 1
        priority mu(id, j)
        kind reallocation

    edge arrive: Approach -> Attach
        do attached[target] := attached[target] + 1
        kind allocation

    edge lift: AttachLead -> Transport
        when attached[target] >= k[target]
        kind allocation

    edge join: Attach -> Transport
        when attached[target] >= k[target]
        kind allocation

    edge deliver: Transport -> Explore
        do delivered[target] := true, target := -1
        kind allocation
}

system {
    robots: Robot[N]
    goal: forall j in 0..M - 1: delivered[j]
}
