-- Turns its entity about the vertical axis. Parameter: degrees_per_second (default 45).

local rate = math.rad(params.degrees_per_second or 45)

function update(dt)
  entity:rotate(0, 1, 0, rate * dt)
end
