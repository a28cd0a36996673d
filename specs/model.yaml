# Imported by scripts/import_published.sh (ostrich-import mjcf) from the OstrichRL
# model, commit 206a603: ostrich.xml (full), ostrich_neck.xml (neck),
# ostrich_legs_torque.xml (legs-torque). MIT licence; see specs/PROVENANCE.md.
# Wrap repairs by ostrich-repair-paths --repair full=published --repair neck=published-neck (report: reports/path_repairs/).
# Variant flexion-first added by ostrich-study hip-flexion-first --add-variant.
# Variant legs added by ostrich-study legs-variant --add-variant.
variants:
  full: {model_name: ostrich}
  neck: {model_name: ostrich_neck}
  legs-torque: {model_name: ostrich_legs_torque}
  published: {model_name: ostrich}
  published-neck: {model_name: ostrich_neck}
  flexion-first:
    description: 'full with each hip''s hinges flexion first (y, x, z): Rankin et al. 2016''s hip, his
      coordinate ranges as limits (ostrich-study hip-flexion-first). Its wrapping is repaired only within
      the published limits: 13 hip muscles jump beyond them (reports/hip_flexion_first)'
    model_name: ostrich
    base: full
    hinge_order:
      r_femur: [r_hip_y, r_hip_x, r_hip_z]
      l_femur: [l_hip_y, l_hip_x, l_hip_z]
    joint_ranges_rad:
      r_hip_y: [-1.6345, 0.6344]
      r_hip_x: [-0.7854, 0.7854]
      r_hip_z: [-0.7854, 0.7854]
      l_hip_y: [-1.6345, 0.6344]
      l_hip_x: [-0.7854, 0.7854]
      l_hip_z: [-0.7854, 0.7854]
  legs:
    description: 'full with the neck and head welded to the trunk at their mean pose over the cyclic clip
      and the 68 leg muscles only (for tracking and running: half the actions, none of the neck''s wrapped
      paths); ostrich-study legs-variant'
    model_name: ostrich
    base: full
    fixed_bodies: [vertebra*, head]
    muscle_groups: [leg]
    fixed_pose_rad: {v1_y: 0.009039, v1_x: 0.001107, v2_y: 0.141989, v2_x: 0.036557, v3_y: 0.146117, v3_x: 0.033645,
      v4_y: -0.328552, v4_x: 0.019729, v5_y: -0.407108, v5_x: -0.009116, v6_y: -0.465122, v6_x: -0.01688,
      v7_y: -0.172655, v7_x: -0.030336, v8_y: 0.05972, v8_x: -0.029583, v9_y: 0.054767, v9_x: -0.03345,
      v10_y: 0.423995, v10_x: -0.029825, v11_y: 0.303992, v11_x: -0.035262, v12_y: 0.237721, v12_x: -0.050174,
      v13_y: 0.184948, v13_x: -0.060963, v14_y: 0.113876, v14_x: -0.029929, v15_y: -0.034375, v15_x: -0.021569,
      v16_y: 0.028754, v16_x: -0.034157, v17_y: 0.010777, v17_x: 0.123123, head_y: 0.034178, head_x: 0.016863}
option: {timestep: 0.0025}
compiler: {balanceinertia: true}
statistic:
  center: [0.0, 0.0, 1.0]
  extent: 2.0
visual.headlight:
  ambient: [0.4000000059604645, 0.4000000059604645, 0.4000000059604645]
  diffuse: [0.800000011920929, 0.800000011920929, 0.800000011920929]
  specular: [0.10000000149011612, 0.10000000149011612, 0.10000000149011612]
visual.quality: {shadowsize: 2048}
textures:
- name: skybox
  builtin: mjBUILTIN_GRADIENT
  height: 800
  mark: mjMARK_RANDOM
  markrgb: [1.0, 1.0, 1.0]
  rgb1: [0.4, 0.6, 0.8]
  rgb2: [0.0, 0.0, 0.0]
  type: mjTEXTURE_SKYBOX
  width: 800
- name: plane
  builtin: mjBUILTIN_CHECKER
  height: 10
  rgb1: [0.2, 0.3, 0.4]
  rgb2: [0.3, 0.4, 0.5]
  type: mjTEXTURE_2D
  width: 10
- name: grid
  builtin: mjBUILTIN_CHECKER
  height: 300
  mark: mjMARK_EDGE
  markrgb: [0.2, 0.3, 0.4]
  rgb1: [0.1, 0.2, 0.3]
  rgb2: [0.2, 0.3, 0.4]
  type: mjTEXTURE_2D
  width: 300
materials:
- name: plane
  reflectance: 0.20000000298023224
  texrepeat: [5.0, 5.0]
  textures: ['', plane, '', '', '', '', '', '', '', '']
- name: grid
  reflectance: 0.20000000298023224
  textures: ['', grid, '', '', '', '', '', '', '', '']
  texuniform: true
- name: bone
  reflectance: 1.0
  rgba: [0.6800000071525574, 0.6399999856948853, 0.5699999928474426, 1.0]
  shininess: 0.0
  specular: 0.0
meshes:
- {name: pelvis, file: pelvis.stl}
- {name: r_femur, file: r_femur.stl}
- {name: r_tibiotarsus, file: r_tibiotarsus.stl}
- {name: r_tarsometatarsus, file: r_tarsometatarsus.stl}
- {name: r_phalanx1, file: r_phalanx1.stl}
- {name: r_phalanx2, file: r_phalanx2.stl}
- {name: r_phalanx3, file: r_phalanx3.stl}
- {name: r_phalanx4, file: r_phalanx4.stl}
- {name: r_thumb, file: r_thumb.stl}
- {name: l_femur, file: l_femur.stl}
- {name: l_tibiotarsus, file: l_tibiotarsus.stl}
- {name: l_tarsometatarsus, file: l_tarsometatarsus.stl}
- {name: l_phalanx1, file: l_phalanx1.stl}
- {name: l_phalanx2, file: l_phalanx2.stl}
- {name: l_phalanx3, file: l_phalanx3.stl}
- {name: l_phalanx4, file: l_phalanx4.stl}
- {name: l_thumb, file: l_thumb.stl}
- {name: ribcage, file: ribcage.stl}
- {name: vertebra1, file: vertebra1.stl}
- {name: vertebra2, file: vertebra2.stl}
- {name: vertebra3, file: vertebra3.stl}
- {name: vertebra4, file: vertebra4.stl}
- {name: vertebra5, file: vertebra5.stl}
- {name: vertebra6, file: vertebra6.stl}
- {name: vertebra7, file: vertebra7.stl}
- {name: vertebra8, file: vertebra8.stl}
- {name: vertebra9, file: vertebra9.stl}
- {name: vertebra10, file: vertebra10.stl}
- {name: vertebra11, file: vertebra11.stl}
- {name: vertebra12, file: vertebra12.stl}
- {name: vertebra13, file: vertebra13.stl}
- {name: vertebra14, file: vertebra14.stl}
- {name: vertebra15, file: vertebra15.stl}
- {name: vertebra16, file: vertebra16.stl}
- {name: vertebra17, file: vertebra17.stl}
- {name: r_humerus, file: r_humerus.stl}
- {name: r_ulna, file: r_ulna.stl}
- {name: r_radius, file: r_radius.stl}
- {name: r_hand, file: r_hand.stl}
- {name: l_humerus, file: l_humerus.stl}
- {name: l_ulna, file: l_ulna.stl}
- {name: l_radius, file: l_radius.stl}
- {name: l_hand, file: l_hand.stl}
