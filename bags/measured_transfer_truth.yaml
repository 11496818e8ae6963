# The truth gangway of bags/measured_transfer: config/g25.yaml with three values changed, as
# a gangway whose base spring has softened, whose torsion is stiffer than modelled and whose
# damping is higher (k_r x0.8, G x1.3, eta x1.5). g25 make-bag --truth records its measured
# response; g25 calibrate --fit ... should find these values from it (bags/README.md).
# G25 gangway parameters: thesis Appendix A as the thesis evidently computed with it.
# SI units throughout. Provenance of each value is given beside it:
#   [A]        printed in thesis Appendix A.1
#   [A, swap]  Appendix A value, with the two second moments of area exchanged: read literally
#              (I_zz for vertical bending) the model gives w1 = 9.63 rad/s at 25 m, +60 % on
#              Table 4.1; exchanged, with the base spring below, all five vertical modes fall
#              within 3 % of Table 4.1 and the lateral bending mode lands on Table 4.2's
#              10.29 rad/s (docs/VALIDATION.md). config/g25_literal.yaml is the printed set.
#   [fit]      identified from the thesis's own results (docs/VALIDATION.md shows how)
#   [thesis X] stated in the thesis text at X
#   [assumed]  not given by the thesis: an engineering estimate, with its reason
main_boom:
  length_m: 12.9                       # [A] L_M
  mass_kg: 2181.0                      # [A] m_M; mass per length m_M / L_M
  second_moment_vertical_m4: 0.0012    # [A, swap] printed as I_xxM
  second_moment_lateral_m4: 0.0018     # [A, swap] printed as I_zzM
  torsion_constant_m4: 2.265e-5        # [A] J_M
  warping_constant_m6: 0.0             # [thesis 3.1.2] Γ_M: Saint-Venant torsion, warping neglected;
                                       #   the four-chord estimate is 7.7e-4 (docs/VALIDATION.md §1.6)
  torsional_inertia_kg_m2: 10288.0     # [A] I_gM about the shear centre, spread uniformly over L_M
  shear_centre_offset_m: 0.3           # [assumed] e: shear centre of an open U lies below its floor;
                                       #   the thesis's Ansys value is not published
  chord_vertical_m: 0.65               # [assumed] outer-fibre distance for vertical bending: half the
                                       #   1.3 m truss depth of a G25 side truss
  chord_lateral_m: 0.80                # [assumed] outer-fibre distance for lateral bending: four equal
                                       #   chords (thesis eq. 3.12) give sqrt(I_lat / I_vert) * 0.65 m
t_boom:
  length_m: 13.2                       # [A] L_T
  mass_kg: 1365.0                      # [A] m_T
  second_moment_vertical_m4: 7.5134e-4 # [A, swap] printed as I_xxT
  second_moment_lateral_m4: 9.7030e-4  # [A, swap] printed as I_zzT
  torsion_constant_m4: 1.72e-5         # [A] J_T
  warping_constant_m6: 0.0             # [thesis 3.1.2] Γ_T, as the main boom (estimate 2.9e-4)
  torsional_inertia_kg_m2: 8282.0      # [A] I_gT
  shear_centre_offset_m: 0.3           # [assumed] as the main boom
  chord_vertical_m: 0.55               # [assumed] the T-boom nests inside the main boom: 1.1 m depth
  chord_lateral_m: 0.625               # [assumed] four equal chords: sqrt(I_lat / I_vert) * 0.55 m
material:
  youngs_modulus_pa: 2.10e+11          # [A] E
  shear_modulus_pa: 5.98e+10  # truth: x1.3 of config/g25.yaml
base:
  rotational_stiffness_n_m_rad: 3.28e+07  # truth: x0.8 of config/g25.yaml
                                       #   printed 2 x 2.07e8 N m/rad is in g25_literal.yaml
  luff_inertia_kg_m2: 2.0e+3           # [assumed] I_bx: hinge, luffing-cylinder rods and boom foot;
                                       #   the boom's own distributed inertia is in the FE mass
  slew_inertia_kg_m2: 2.0e+4           # [assumed] I_bz: transfer deck and slew ring (about 5 t at 2 m)
extension:
  retracted_length_m: 16.0             # [A] L_r
  extended_length_m: 25.0              # [A] L_Te
  telescope_speed_m_s: 1.0             # [thesis 4.4.3] U_t
damping:
  kelvin_voigt_eta_s: 0.01335  # truth: x1.5 of config/g25.yaml
wind:
  drag_coefficient: 1.65               # [A] C_D
  air_density_kg_m3: 1.225             # [assumed] ISA sea level
  exposed_width_m: 0.6                 # [assumed] L_eff: a 1.3 m deep side truss at solidity ~0.45
loads:
  person_mass_kg: 100.0                # [assumed] one person with PPE, the usual design person mass
  decay_test_mass_kg: 300.0            # [thesis 3.2.5] mass hung at the tip in the free-decay test
  gravity_m_s2: 9.81                   # [assumed] standard gravity, rounded as in practice
joints:
  luff_min_rad: -0.4363                # [thesis 4.4.1] -25 deg: the -20 deg manoeuvre with margin
  luff_max_rad: 0.4363                 # [assumed] +25 deg
  luff_rate_rad_s: 0.03840             # [thesis 4.4.1] 2.2 deg/s
  luff_torque_n_m: 4.77e+5             # [thesis 4.4.1] the luffing cylinders; they also carry the dead-weight moment
  slew_rate_rad_s: 0.17453             # [thesis 4.4.2] 10 deg/s
  slew_torque_n_m: 3.18e+5             # [thesis 4.4.2]
  telescope_acceleration_m_s2: 0.5     # [assumed] T-boom winch: 1 m/s reached in 2 s
  drive_bandwidth_hz: 1.0              # [assumed] natural frequency of each kinematic drive's position
                                       #   servo, critically damped; not in the thesis (docs/VALIDATION.md 7)
mesh:
  elements: 30                         # total beam elements, spread over the three segments by length
overlap:                               # the wheel interfaces at both overlap ends (the T-boom's root
                                       #   and the main boom's tip; thesis chapter 6): .inf is a rigid
                                       #   tie, all .inf the thesis's summed-section overlap (3.1)
  vertical_stiffness_n_m: .inf         # [thesis 3.1] rigid; a wheel set with its brackets is more like
                                       #   5e7 N/m per end [assumed], docs/VALIDATION.md 1.5
  lateral_stiffness_n_m: .inf          # [thesis 3.1] rigid; the guide rollers
  vertical_rotational_stiffness_n_m_rad: .inf  # [thesis 3.1] rigid; a wheel line carries no moment (0)
  lateral_rotational_stiffness_n_m_rad: .inf   # [thesis 3.1] rigid
  torsional_stiffness_n_m_rad: .inf    # [thesis 3.1] rigid; wheels left and right of a track b give
                                       #   k (b/2)^2, 1.25e7 N m/rad for 5e7 N/m and b = 1 m
