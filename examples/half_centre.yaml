# The half-centre oscillator of the thesis' table04 (IFA2, t_reset 0.3 s): two identical
# neurons, mutual inhibition. Run it with
#   cpg simulate examples/half_centre.yaml --duration 10 --out results/example --traces
name: half_centre
h: 0.002
order: gauss-seidel        # or jacobi
integrator: split          # or joint
neurons:
  - {name: CPG1, vthresh: 0.4, a: 10, b: 20, ginc: 0.015, d: -25.94, tau: 1.63, c: 0, t_reset: 0.3}
  - {name: CPG2, vthresh: 0.4, a: 10, b: 20, ginc: 0.015, d: -25.94, tau: 1.63, c: 0, t_reset: 0.3}
connections:
  - {source: CPG1, target: CPG2, weight: -2000}
  - {source: CPG2, target: CPG1, weight: -2000}
