? [complex, key]
: value
format: {a: b}
profiles: {x: y}
