// Queries of models/fischer.ha (hyauto verify models/fischer.ha -q models/fischer.q).
// Mutual exclusion: never two processes in the critical section.
A[] mutex
// The protocol never blocks: some process can always move, now or after a delay.
A[] not deadlock
// A process can enter the critical section.
E<> p[0].cs
