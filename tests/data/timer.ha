// A clock that rings at 5: the invariant forces the edge (explored under intervals).
automaton Timer {
    clock c = 0

    initial mode Wait { invariant c <= 5 }
    mode Ring {}

    edge ring: Wait -> Ring when c >= 5
}

system { t: Timer() }
