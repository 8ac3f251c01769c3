// the queries of lamp.ha, with what they answer
E<> lamp.Broken          // satisfied: 5 steps
A[] lamp.n <= 2          // satisfied
/* a block comment
   over two lines */
A[] not broken           // not satisfied: 5 steps

A<> broken               // satisfied: Off and On are urgent
