// A lamp switched on and off twice, then broken: Off and On are urgent, so no time
// passes before it breaks.  Six states: (Off,0) (On,1) (Off,1) (On,2) (Off,2) (Broken,2),
// five moves in a line; Broken has no move (a deadlock) and time passes there for ever.
automaton Lamp {
    discrete int n in 0..3 = 0

    initial urgent mode Off {}
    urgent mode On {}
    mode Broken {}

    edge switch_on: Off -> On when n < 2 do n := n + 1
    edge switch_off: On -> Off
    edge fail: Off -> Broken when n == 2
}

system {
    lamp: Lamp()
    property broken: lamp.Broken
}
