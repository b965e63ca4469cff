# A new dance from data alone (docs/new_dance.md): raise the right hand, wave hello, put it on the hip.
name: wave_hello
source: "docs/new_dance.md, the tutorial's example"
steps:
  - {id: 1, description: "Raise the right hand beside the head (palm forward)", duration_s: 1.2,
     do: !Reach {hand: right, landmark: right_shoulder_top, offset_T_m: [0.05, -0.25, 0.30], palm_normal_T: [1, 0, 0]}}
  - {id: 2, description: "Wave hello from the wrist", duration_s: 3.0,
     do: !Oscillate {amplitudes_deg: {right_wrist_deviation: 15}, frequency_hz: 1.0, cycles: 3}}
  - {id: 3, description: "Put the hand on the hip", duration_s: 1.2,
     do: !Reach {hand: right, landmark: right_hip, offset_T_m: [0.0, -0.02, 0.0]}}
