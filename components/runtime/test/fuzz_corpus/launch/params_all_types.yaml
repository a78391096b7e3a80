enabled: false
count: 7
rate_hz: 250.5
mode: can
ids: [1, 2, 3]
kd: [0.5, 1.5, 2.5]
names: [a, b]
nested: {gain: 2.0}
