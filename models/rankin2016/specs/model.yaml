# Imported by ostrich-import osim from Rankin2016_Ostrich.osim
variants:
  full: {model_name: Rankin2016_Ostrich}
option:
  gravity: [0.0, -9.80665, 0.0]
compiler: {balanceinertia: true}
meshes: []
