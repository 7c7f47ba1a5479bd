# The paper's figures and numbers as a report profile (framework/src/report/README.md,
# "Report profiles"): the nodes of examples/paper/pipeline.yaml (the quickstart uses the same
# names), the columns and frames each figure reads, and the paper's numbers beside ours.
# Reference: M. R. Kuhn, "Heterogeneity and patterning in the quasi-static behavior of
# granular materials", Granular Matter 4(4), 155-166 (2003); MEASURES.md has the definitions.
title: "The paper and granpipe"
text: >-
  Kuhn's biaxial test of 10,816 disks (Granular Matter 4(4), 155-166, 2003), its figure types
  drawn from this run, and every number MEASURES.md quotes from the paper with five more from
  its text beside what this run gives. A reproduction is judged by trends and orders of
  magnitude; a run of another size or protocol will differ, and no number here is tuned.
  The strain is the axial ε22, drawn as −ε22 (compression to the right); "ε22 = −0.005" picks
  the frame nearest that strain among those strained at least half as much.
strain: {component: yy, negate: true, label: "axial strain −ε_{22}  (–)"}
reference_sets: true

numbers:
  - {quantity: "solid fraction of the compacted packing", theirs: "0.854",
     value: stress.scalars.solid_fraction, at: first}
  - {quantity: "n̄, all particles, compacted", theirs: "≈ 3.95",
     value: coordination.scalars.n_mean, at: first}
  - {quantity: "n̄_eff, attached particles", theirs: "4.14 → 3.50",
     value: coordination.scalars.n_eff_mean, at: [first, last]}
  - {quantity: "m̄, void-cell valence", theirs: "3.87 → 4.66",
     value: void_cells.scalars.m_mean, at: [first, last]}
  - {quantity: "void cells", theirs: "more than 7,500", value: void_cells.scalars.cells,
     at: min, digits: 6}
  - {quantity: "Mean(v̂∥L̄l), ρ = 1", theirs: "about 0.91 → 0.82",
     value: motion.scalars.par_mean_rho1, at: [-0.0005, last]}
  - {quantity: "Mean(v̂∘L̄l), ρ = 1, at the end", theirs: "→ 0.15",
     value: motion.scalars.align_mean_rho1, at: last}
  - {quantity: "contact motions against the mean field, at the end", theirs: "about 40%",
     value: motion.scalars.neg_frac_rho1, at: last, percent: true}
  - {quantity: "pairs at ρ = 1", theirs: "about 18,000", value: motion.scalars.pairs_rho1,
     at: -0.005, digits: 6}
  - {quantity: "pairs at ρ = 10", theirs: "over 250,000", value: motion.scalars.pairs_rho10,
     at: -0.005, digits: 6}
  - {quantity: "void cells deforming against the mean, ε22 = −0.005", theirs: "about 22%",
     value: deformation.scalars.neg_frac, at: -0.005, percent: true}
  # The paper's words are "22% of the material": their share of the cells' area, beside.
  - {quantity: "their share of the area, ε22 = −0.005", theirs: "about 22% (of the material)",
     value: deformation.scalars.neg_area_frac, at: -0.005, percent: true}
  - {quantity: "particles with a negative deviator alignment, ε22 = −0.005",
     theirs: "about 15%", value: stress.scalars.q_neg_frac, at: -0.005, percent: true}
  # From the paper's text (sections 4.3 and 4.4), beyond MEASURES.md's list.
  - {quantity: "Std(pᵏ∥p̄), ε22 = −0.005", theirs: "0.60", value: stress.scalars.p_par_std,
     at: -0.005}
  - {quantity: "Std(qᵏ∥q̄), ε22 = −0.005", theirs: "1.0", value: stress.scalars.q_par_std,
     at: -0.005}
  - {quantity: "Mean(σᵏ∘σ̄), at the end", theirs: "below 0.6",
     value: stress.scalars.align_mean, at: last}
  - {quantity: "top 10% over bottom 10% of the cells' participation, moderate strain",
     theirs: "about 6.5", value: deformation.scalars.top10_over_bottom10, at: -0.0005,
     note: "Negative when the bottom tenth of the cells deforms against the mean field (its
       mean participation is below zero), as in small assemblies"}
  - {quantity: "its numerator: the top 10%'s mean participation over the mean, moderate strain",
     theirs: "—", value: deformation.scalars.top10_over_mean, at: -0.0005}
  - {quantity: "its denominator: the bottom 10%'s over the mean, moderate strain",
     theirs: "—", value: deformation.scalars.bottom10_over_mean, at: -0.0005}
  - {quantity: "smallest top fraction of cells that accounts for the whole, ε22 = −0.005",
     theirs: "31%", value: deformation.scalars.whole_fraction, at: -0.005, percent: true}

figures:
  - name: fig01_stress_strain
    label: "Fig. 1"
    caption: >-
      Deviatoric loading: the rise of the assembly stress σ22 over the initial mean stress
      p0 = tr σ / 2 of the first frame, against the axial strain.
    kind: series
    ylabel: "Δσ_{22} / p_0  (–)"
    lines:
      - {y: stress.scalars.contact_stress.yy, title: granpipe, relative_to_first: true,
         divide_by_first: stress.scalars.contact_stress.mean_diagonal}

  - name: fig03_topology
    label: "Fig. 3"
    caption: >-
      Topological heterogeneity: the coefficients of variation of the particles'
      coordination numbers nᵏ and of the void cells' valences mⁱ.
    kind: series
    ylabel: "coefficient of variation  (–)"
    lines:
      - {y: coordination.scalars.n_eff_cov, title: "Cov(nᵏ), coordination"}
      - {y: void_cells.scalars.m_cov, title: "Cov(mⁱ), valence"}

  - name: fig04_fabric
    label: "Fig. 4"
    caption: >-
      Fabric anisotropy: of the assembly-average fabric, and the mean and standard deviation
      of the local anisotropies αᵏ.
    kind: series
    ylabel: "fabric anisotropy  (–)"
    lines:
      - {y: fabric.scalars.alpha_bar, title: "ᾱ, of the average fabric"}
      - {y: fabric.scalars.alpha_mean, title: "Mean(αᵏ)"}
      - {y: fabric.scalars.alpha_std, title: "Std(αᵏ)"}

  - name: fig05_motion_strain
    label: "Fig. 5"
    caption: >-
      Non-conformity and heterogeneity of the relative motions of contacting particle pairs
      (ρ = 1), against strain.
    kind: series
    ylabel: "normalized inter-particle motion  (–)"
    lines:
      - {y: motion.scalars.par_mean_rho1, title: "Mean(v̂∥L̄l)"}
      - {y: motion.scalars.par_std_rho1, title: "Std(v̂∥L̄l)"}
      - {y: motion.scalars.perp_mean_rho1, title: "Mean(v̂⊥L̄l)"}
      - {y: motion.scalars.align_mean_rho1, title: "Mean(v̂∘L̄l)"}
      - {y: motion.scalars.neg_frac_rho1, title: "fraction against the mean field"}

  - name: fig06_motion_rho
    label: "Fig. 6"
    caption: >-
      Correlation of the relative motions of particle pairs with their discrete distance ρ,
      at {frames}.
    kind: curve
    at: -0.005
    title: "{frame}"
    xlabel: "discrete distance ρ  (contacts)"
    ylabel: "normalized inter-particle motion  (–)"
    xtics: 1
    lines:
      - {y: motion.rho.par_mean, x: rho, title: "Mean(v̂∥L̄l)"}
      - {y: motion.rho.par_std, x: rho, title: "Std(v̂∥L̄l)"}
      - {y: motion.rho.perp_mean, x: rho, title: "Mean(v̂⊥L̄l)"}
      - {y: motion.rho.align_mean, x: rho, title: "Mean(v̂∘L̄l)"}
      - {y: motion.rho.neg_frac, x: rho, title: "fraction against"}

  - name: fig07_motion_theta
    label: "Fig. 7"
    caption: >-
      Normal and tangential relative motions of particle pairs against their orientation θ,
      for ρ = 1 and 3 (heavy: the mean field L̄l), at {frames}.
    size: [1200, 560]
    panels:
      - kind: curve
        at: -0.005
        title: "normal, {frame}"
        xlabel: "pair orientation θ  (degrees)"
        ylabel: "normal motion v̂·η  (–)"
        xtics: 15
        lines:
          - {y: motion.theta.normal_mean_field, x: [theta_lo, theta_hi], where: {rho: 1},
             heavy: true, color: "#1f77b4", title: "ρ = 1, mean field"}
          - {y: motion.theta.normal, x: [theta_lo, theta_hi], where: {rho: 1},
             color: "#1f77b4", title: "ρ = 1"}
          - {y: motion.theta.normal_mean_field, x: [theta_lo, theta_hi], where: {rho: 3},
             heavy: true, color: "#d62728", title: "ρ = 3, mean field"}
          - {y: motion.theta.normal, x: [theta_lo, theta_hi], where: {rho: 3},
             color: "#d62728", title: "ρ = 3"}
      - kind: curve
        at: -0.005
        title: "tangential, {frame}"
        xlabel: "pair orientation θ  (degrees)"
        ylabel: "tangential motion v̂·τ  (–)"
        xtics: 15
        lines:
          - {y: motion.theta.tangential_mean_field, x: [theta_lo, theta_hi], where: {rho: 1},
             heavy: true, color: "#1f77b4", title: "ρ = 1, mean field"}
          - {y: motion.theta.tangential, x: [theta_lo, theta_hi], where: {rho: 1},
             color: "#1f77b4", title: "ρ = 1"}
          - {y: motion.theta.tangential_mean_field, x: [theta_lo, theta_hi], where: {rho: 3},
             heavy: true, color: "#d62728", title: "ρ = 3, mean field"}
          - {y: motion.theta.tangential, x: [theta_lo, theta_hi], where: {rho: 3},
             color: "#d62728", title: "ρ = 3"}

  - name: fig08_ranked_cells
    label: "Fig. 8"
    caption: >-
      Participation of the void cells, ranked in 20 bins by their aligned deformation, at
      {frames}.
    size: [1200, 520]
    panels:
      - kind: bars
        at: -0.0005
        title: "{frame}"
        xlabel: "bin, ranked by L^i∥L̄ (20 bins)"
        ylabel: "share of L̄∥L̄  (–)"
        lines:
          - {y: deformation.ranked.share, x: bin, x_offset: 1}
      - kind: bars
        at: -0.005
        title: "{frame}"
        xlabel: "bin, ranked by L^i∥L̄ (20 bins)"
        ylabel: "share of L̄∥L̄  (–)"
        lines:
          - {y: deformation.ranked.share, x: bin, x_offset: 1}

  - name: fig09_microbands
    label: "Fig. 9"
    caption: >-
      Microbands: the void cells coloured by their deformation filtered as Lⁱ·Φ (the
      right-shear mode), at {frames}.
    size: [900, 820]
    kind: cell_map
    at: -0.0005
    value: deformation.cells.filter_norm
    title: "void cells at {frame}"
    ylabel: "microband filter L^i·Φ / |L̄|  (–)"

  - name: fig10_spins
    label: "Fig. 10"
    caption: >-
      Particle spins over the mean-field rate, ωᵏ/|L̄|, of the particles the rotation node's
      sign filter shows (the others grey), at {frames}.
    size: [900, 820]
    kind: particle_map
    at: -0.0005
    value: rotation.particles.omega_norm
    show: rotation.particles.shown
    title: "particle spins at {frame}"
    ylabel: "spin ω^k / |L̄|  (–)"

  - name: fig11_stress_strain_stats
    label: "Fig. 11"
    caption: >-
      Non-conformity and heterogeneity of the particle stresses σᵏ, against strain.
      Std(qᵏ∥q̄) is left out where the assembly is nearly isotropic (|q̄| < 0.1 p̄), since
      qᵏ∥q̄ divides by q̄.
    kind: series
    ylabel: "normalized local stress  (–)"
    lines:
      - {y: stress.scalars.par_mean, title: "Mean(σᵏ∥σ̄)"}
      - {y: stress.scalars.par_std, title: "Std(σᵏ∥σ̄)"}
      - {y: stress.scalars.perp_mean, title: "Mean(σᵏ⊥σ̄)"}
      - {y: stress.scalars.align_mean, title: "Mean(σᵏ∘σ̄)"}
      - {y: stress.scalars.p_par_std, title: "Std(pᵏ∥p̄)"}
      - {y: stress.scalars.q_par_std, title: "Std(qᵏ∥q̄)",
         mask: {of: stress.scalars.q_bar, below: 0.1, times: stress.scalars.p_bar}}

  - name: fig12_stress_histograms
    label: "Fig. 12"
    caption: >-
      Histograms of the participation of the local mean and deviator stress in the
      assembly's, pᵏ∥p̄ and qᵏ∥q̄, at {frames} (the open-ended end bins left out).
    size: [1200, 520]
    panels:
      - kind: bars
        at: -0.005
        title: "(a) local mean stress, {frame}"
        xlabel: "p^k∥p̄  (–)"
        ylabel: "particles  (count)"
        lines:
          - {y: stress.histogram.p_par, x: [lo, hi]}
      - kind: bars
        at: -0.005
        title: "(b) local deviator stress, {frame}"
        xlabel: "q^k∥q̄  (–)"
        ylabel: "particles  (count)"
        lines:
          - {y: stress.histogram.q_par, x: [lo, hi]}
