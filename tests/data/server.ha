// A server takes a request (Idle -> Busy), then serves it (Busy -> Done) or drops it
// (Busy -> Idle).  Busy is urgent; time may pass for ever in Idle and in Done.
// Three states, four moves: Idle -req-> Busy, Busy -ok-> Done, Busy -drop-> Idle,
// Done -again-> Idle.
automaton Server {
    initial mode Idle {}
    urgent mode Busy {}
    mode Done {}

    edge req: Idle -> Busy
    edge ok: Busy -> Done
    edge drop: Busy -> Idle
    edge again: Done -> Idle
}

system {
    srv: Server()
    property done: srv.Done
}
