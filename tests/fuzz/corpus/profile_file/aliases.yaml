a: &x [*x, *x]
b: *x
format: *y
