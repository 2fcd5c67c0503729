# The paper's numbers and claims (../paper/hypember-paper.tex), each typed once: Tables 1-4, and the
# statements its text makes. hypember.claims reads this file; a claim's `paper` text may quote the
# numbers below through format fields ({training}, {cases_best}, {case[env][agent][condition]}),
# so that a number lives here once.

agents: [hyperl, hypember, sunrise, polyl0_td3, td3]  # the tables' order
ensembles: [hypember, sunrise]
scenarios: [measurement, misspecification, combined]
conditions: [ideal, measurement, misspecification, combined]  # Tables 2 and 4's rows

envs:  # per environment: its display name, its training table, its fixed case's levels
  ks: {name: KS, training_table: 1, case_levels: "measurement 20 %, misspecification 30 %"}
  gyre: {name: gyre, training_table: 3, case_levels: "measurement 40 %, misspecification 40 %"}

training:  # Tables 1 and 3: the training reward, mean and std over the paper's seeds
  seeds: 5
  ks: {hyperl: [-70.4, 6.2], hypember: [-82.9, 8.4], sunrise: [-143.0, 77.9], polyl0_td3: [-186.4, 66.8],
       td3: [-207.9, 48.5]}
  gyre: {hypember: [-28.6, 5.5], hyperl: [-34.2, 1.3], sunrise: [-49.3, 7.4], polyl0_td3: [-69.0, 2.2],
         td3: [-76.5, 5.5]}

cases:  # Tables 2 and 4: the fixed case's return per condition
  ks:
    hypember: {ideal: -53.6, measurement: -67.1, misspecification: -61.1, combined: -76.7}
    sunrise: {ideal: -59.4, measurement: -70.8, misspecification: -73.7, combined: -84.7}
    hyperl: {ideal: -52.6, measurement: -68.1, misspecification: -66.7, combined: -89.1}
  gyre:
    hypember: {ideal: -9.75, measurement: -315.9, misspecification: -9.12, combined: -307.8}
    sunrise: {ideal: -8.80, measurement: -629.8, misspecification: -8.31, combined: -631.40}
    hyperl: {ideal: -44.65, measurement: -376.59, misspecification: -155.2, combined: -368.09}

claims:  # in the verdict table's order; key, the full statement, the short title (its section's
  # heading), what the table's row says, and the paper's number
  - key: training
    claim: Training ranking (Tables 1, 3)
    title: Training ranking
    says: HypeRL trains best on KS, HypEMBER on the gyre (Tables 1, 3)
    paper: "{training}"
  - key: cases
    claim: "Fixed cases: HypEMBER best under uncertainty (Tables 2, 4)"
    title: Fixed cases
    says: HypEMBER is best in the uncertain fixed cases (Tables 2, 4)
    paper: "{cases_best}"
  - key: ensembles
    claim: The ensembles degrade least (measurement, 0 to 30-40 %)
    title: Ensembles degrade least
    says: the ensembles lose least to 30-40 % measurement noise (Figs. 3, 10)
    paper: Figs. 3, 10 (curves, no numbers)
  - key: ua
    claim: UA with lambda 0.25 helps at high noise (measurement, 30-40 %)
    title: UA helps
    says: UA at lambda 0.25 beats the mean action at 30-40 % noise (App. D)
    paper: Appendix D (curves, no numbers)
  - key: hypember_sunrise
    claim: HypEMBER beats SUNRISE under uncertainty (5-40 %)
    title: HypEMBER beats SUNRISE
    says: HypEMBER beats SUNRISE at 5-40 % uncertainty (Figs. 3-5, 10-12)
    paper: "Figs. 3-5, 10-12; Table 2 at mu 0.175: {case[ks][hypember][measurement]:g} against
      {case[ks][sunrise][measurement]:g} (measurement)"
  - key: hyperl_low
    claim: HypeRL best at low noise (measurement, 0-10 %)
    title: HypeRL best at low noise
    says: HypeRL is best at 0-10 % noise (Figs. 3, 10)
    paper: Figs. 3, 10 (curves, no numbers)
  - key: polyl0
    claim: PolyL0-TD3 least affected by misspecification (KS, 0 to 30-40 %)
    title: PolyL0-TD3 least affected
    says: PolyL0-TD3 loses least to misspecified KS (Fig. 4)
    paper: Fig. 4 (curves, no numbers)
  - key: q_std
    claim: Ensemble Q std grows with noise (Figs. 9, 14)
    title: Q std grows with noise
    says: the ensemble's Q spread grows with noise (Figs. 9, 14)
    paper: Figs. 9, 14 (maps, no numbers)
  - key: stability
    claim: "Abstract: HypEMBER trains more stably than SUNRISE"
    title: HypEMBER more stable
    says: HypEMBER trains more stably than SUNRISE (abstract)
    paper: "Figs. 2, 10 (curves: smoother, less spread over seeds)"
  - key: robust
    claim: "Abstract: HypEMBER most robust (30-40 %, every scenario, against each agent)"
    title: HypEMBER most robust
    says: HypEMBER is most robust at 30-40 %, all scenarios (abstract)
    paper: Figs. 3-5, 10-12 (curves, no numbers)
  - key: classical
    claim: "Competence: the best agent within 2x classical control's cost (0 %)"
    title: Within 2x classical
    says: the best agent costs at most 2x classical control without noise
    paper: none (the paper shows no reference controller)
    project: true  # the project's own check, not the paper's claim
  - key: zero
    claim: "Competence: every agent beats zero action (0 %)"
    title: Beats zero action
    says: every agent beats zero action without noise
    paper: none (the paper shows no reference controller)
    project: true
