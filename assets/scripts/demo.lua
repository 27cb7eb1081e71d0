-- Coal's built-in demo scene, built from Lua: the same content as assets/demo.scene.ron (Keenan
-- Crane's Spot on a ground plane with a few boxes, lit by a sun, two point lights and a spot
-- light, all casting shadows, seen from the same camera), with the warm lamp circling Spot.
-- Paths are relative to this file.
--
--   coal render --script assets/scripts/demo.lua --out demo.png
--   coal view --script assets/scripts/demo.lua      (edit orbit_lamp.lua while it runs)

scene.set_environment {
  sky_ambient = { 0.14, 0.16, 0.2 },
  ground_ambient = { 0.05, 0.045, 0.04 },
  background = { 0.02, 0.025, 0.035 },
}

scene.spawn {
  name = "Camera",
  transform = { translation = { -2.6, 2.4, -4.8 }, rotation = { 0.03726, 0.95989, 0.15514, -0.23056 } },
  camera = { fov_y_degrees = 46, near = 0.05 },
}

scene.spawn {
  name = "Spot",
  transform = { translation = { 0, 0.737, 0 } },
  render = {
    model = assets.obj("../spot/spot_triangulated.obj"),
    material = assets.material { roughness = 0.55, base_color_texture = "../spot/spot_texture.png" },
  },
}

scene.spawn {
  name = "Ground",
  transform = { scale = { 12, 1, 12 } },
  render = {
    model = assets.plane(),
    material = assets.material { base_color = { 0.5, 0.52, 0.55, 1 }, roughness = 0.9 },
    casts_shadows = false,
  },
}

local cube = assets.cube()

scene.spawn {
  name = "Crate",
  transform = {
    translation = { -1.6, 0.35, 0.9 },
    rotation = { 0, 0.17365, 0, 0.98481 },
    scale = { 0.7, 0.7, 0.7 },
  },
  render = { model = cube, material = assets.material { base_color = { 0.7, 0.45, 0.25, 1 }, roughness = 0.7 } },
}

local pillar = scene.spawn {
  name = "Pillar",
  transform = {
    translation = { 1.5, 0.6, 1.2 },
    rotation = { 0, -0.30071, 0, 0.95372 },
    scale = { 0.5, 1.2, 0.5 },
  },
  render = { model = cube, material = assets.material { base_color = { 0.35, 0.4, 0.6, 1 }, roughness = 0.4 } },
}

scene.spawn {
  name = "Small box",
  parent = pillar,
  transform = { translation = { 0, 0.7, 0 }, scale = { 0.8, 0.2, 0.8 } },
  render = { model = cube, material = assets.material { base_color = { 0.8, 0.8, 0.75, 1 }, roughness = 0.3 } },
}

scene.spawn {
  name = "Sun",
  transform = { rotation = { -0.16196, 0.83335, 0.41892, 0.32218 } },
  light = { kind = "directional", color = { 1, 0.95, 0.88 }, intensity = 2.2, casts_shadows = true },
}

scene.spawn {
  name = "Warm lamp",
  transform = { translation = { -1.4, 1.3, -1.2 } },
  light = { kind = "point", color = { 1, 0.6, 0.3 }, intensity = 3, range = 5, casts_shadows = true },
  -- Circles 0.6 m around a point beside where it starts, once every 8 seconds or so.
  script = "orbit_lamp.lua",
  params = { radius = 0.6, speed = 0.8 },
}

scene.spawn {
  name = "Cool lamp",
  transform = { translation = { 1.9, 1.1, -0.6 } },
  light = { kind = "point", color = { 0.35, 0.55, 1 }, intensity = 3, range = 5, casts_shadows = true },
}

scene.spawn {
  name = "Spotlight",
  transform = { translation = { 1.2, 3.6, -2.2 }, rotation = { -0.10467, 0.87775, 0.41049, 0.22382 } },
  light = {
    kind = "spot",
    color = { 1, 1, 0.95 },
    intensity = 10,
    range = 10,
    inner_cone_degrees = 14,
    outer_cone_degrees = 22,
    casts_shadows = true,
  },
}
