a: &x {b: 1}
c: *x
d: 1
d: 2
