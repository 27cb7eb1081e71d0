-- The Lua half of Coal's script sandbox. It runs once in every script state, before any script,
-- with the state's only copies of the functions it wraps: once it returns, the originals are
-- reachable only as upvalues here, and scripts have no debug library to read upvalues with.
local spent, charge, describe, write_log, calls = ...

local G = _G
local type, error, select, rawget, rawlen, tostring = type, error, select, rawget, rawlen, tostring
local tointeger, floor, log2 = math.tointeger, math.floor, math.log
local raw_pcall, raw_xpcall, raw_load, raw_setmetatable = pcall, xpcall, load, setmetatable
local raw_collect = collectgarbage
local raw_resume, raw_close = coroutine.resume, coroutine.close
local concat = table.concat

-- Disk access, binary-chunk dumps and stderr writes.
G.dofile, G.loadfile, G.warn, G.print = nil, nil, nil, nil
string.dump = nil

-- getmetatable("") would hand out the string metatable; scripts get `false` instead.
getmetatable("").__metatable = false

-- Once a call is over budget, the budget's error must not be caught and ignored: every
-- protected call re-raises it, so the script unwinds to the host. Errors the scene API raised
-- reach scripts as "file:line: message" strings, like Lua's own.
local function settle(ok, ...)
  if ok then return ok, ... end
  if spent() then error((...), 0) end
  if type((...)) == "userdata" then return false, describe((...)) end
  return false, ...
end
function G.pcall(f, ...) return settle(raw_pcall(f, ...)) end

-- An error raised from a hook leaves Lua's "hooks allowed" flag off until a protected call
-- catches it, so a message handler run for the budget's error would run unhooked, with no limit.
-- It is never called for that error.
function G.xpcall(f, handler, ...)
  return settle(raw_xpcall(f, function(e)
    if spent() then return e end
    return handler(describe(e))
  end, ...))
end

-- The same flag stays off in a coroutine the budget's error killed, and closing it would run
-- its pending __close handlers unhooked: such a coroutine is never closed.
local stopped = raw_setmetatable({}, { __mode = "k" })
local function resumed(co, ok, ...)
  if not ok and spent() then stopped[co] = true end
  return settle(ok, ...)
end
function coroutine.resume(co, ...) return resumed(co, raw_resume(co, ...)) end
function coroutine.close(co)
  if stopped[co] then return false, "the coroutine was stopped by the instruction budget" end
  return settle(raw_close(co))
end

-- coroutine.wrap on top of the two above, so it gets the same treatment; like the library's, it
-- closes a coroutine that failed and raises its error.
local raw_create, raw_status = coroutine.create, coroutine.status
local function unwrapped(co, ok, ...)
  if ok then return ... end
  local e = ...
  if not stopped[co] and raw_status(co) == "dead" then raw_close(co) end
  error(e, 0)
end
function coroutine.wrap(f)
  local co = raw_create(f)
  return function(...) return unwrapped(co, coroutine.resume(co, ...)) end
end

-- Text chunks only; the environment argument keeps its meaning (absent, nil or a table).
function G.load(chunk, name, _mode, ...)
  if type(chunk) == "string" and #chunk > 256 then charge(#chunk // 4) end
  local f, err
  if select("#", ...) > 0 then f, err = raw_load(chunk, name, "t", (...))
  else f, err = raw_load(chunk, name, "t") end
  if f == nil and spent() then error(err, 0) end
  return f, err
end

-- A finaliser runs whenever the collector decides, inside some other call, and its errors are
-- swallowed: it could dodge the budget. Lua only marks an object for finalisation when its
-- metatable has __gc at setmetatable time, so refusing it here is enough.
function G.setmetatable(t, mt)
  if type(mt) == "table" and rawget(mt, "__gc") ~= nil then
    error("scripts may not set __gc metamethods", 2)
  end
  return raw_setmetatable(t, mt)
end

-- A full collection is a single call that can take tens of milliseconds; only the count is safe.
function G.collectgarbage(option)
  if option == "count" then return raw_collect("count") end
  error("collectgarbage: only \"count\" is available to scripts", 2)
end

local function joined(...)
  local parts = {}
  for i = 1, select("#", ...) do parts[i] = tostring((select(i, ...))) end
  return concat(parts, "\t")
end
function G.print(...) write_log("info", joined(...)) end
G.log = {
  debug = function(...) write_log("debug", joined(...)) end,
  info = function(...) write_log("info", joined(...)) end,
  warn = function(...) write_log("warn", joined(...)) end,
  error = function(...) write_log("error", joined(...)) end,
}

-- Library functions that loop in C over their input run no VM instructions, so a loop of
-- calls on a large string or table would barely touch the budget: the ones whose work is
-- proportional to a size they know are charged by it. Small sizes skip the charge (it costs a
-- call into Rust): their work is bounded anyway. Pattern searches (find, match, gmatch) are
-- bounded by their worst case instead (below).
local SMALL = 256
local function whole_string(f)
  return function(s, ...)
    if type(s) == "string" and #s > SMALL then charge(#s // 4) end
    return f(s, ...)
  end
end
for _, name in G.ipairs { "gsub", "lower", "reverse", "upper" } do
  string[name] = whole_string(string[name])
end

-- Lua's pattern matcher backtracks in C, out of the budget's reach: on a subject of n bytes, each
-- repetition item ('*', '+' or '-' after a single-character class) can retry up to n positions
-- for every position of the item before it, and an unanchored pattern starts at every byte, so a
-- call can take about n^(q+1) steps for q such items (each '?' doubles it). A call whose bound
-- passes MATCH_STEPS (about a tenth of a second) is refused with an error instead of stalling
-- the frame; plain finds and patterns without repetitions are linear and always run.
local MATCH_STEPS = 1e8
local byte, sub_ = string.byte, string.sub
local function pattern_cost(p)
  local i, n = 1, #p
  local anchored = byte(p, 1) == 94 -- '^'
  if anchored then i = 2 end
  local repeats, optional = 0, 0
  while i <= n do
    local c = byte(p, i)
    local class = true
    if c == 40 or c == 41 then -- '(' and ')': captures, not classes
      class, i = false, i + 1
    elseif c == 37 then -- '%'
      local d = byte(p, i + 1)
      if d == 98 then -- %bxy
        class, i = false, i + 4
      elseif d == 102 then -- %f[set]: a frontier, then its set
        class, i = false, i + 2
        if byte(p, i) == 91 then
          i = i + 1
          if byte(p, i) == 93 then i = i + 1 end
          while i <= n and byte(p, i) ~= 93 do i = i + (byte(p, i) == 37 and 2 or 1) end
          i = i + 1
        end
      else
        i = i + 2
      end
    elseif c == 91 then -- '[set]'
      i = i + 1
      if byte(p, i) == 94 then i = i + 1 end
      if byte(p, i) == 93 then i = i + 1 end
      while i <= n and byte(p, i) ~= 93 do i = i + (byte(p, i) == 37 and 2 or 1) end
      i = i + 1
    else
      i = i + 1
    end
    if class and i <= n then
      local q = byte(p, i)
      if q == 42 or q == 43 or q == 45 then
        repeats, i = repeats + 1, i + 1
      elseif q == 63 then
        optional, i = optional + 1, i + 1
      end
    end
  end
  return repeats, optional, anchored
end
local function bounded(name, f, plain_at)
  return function(s, p, ...)
    if type(s) == "string" and type(p) == "string" and not (plain_at and select(plain_at, ...)) then
      local repeats, optional, anchored = pattern_cost(p)
      local n = #s + 1
      local steps = (anchored and 1 or n) * n ^ repeats * 2 ^ optional
      if (repeats > 0 or optional > 0) and steps > MATCH_STEPS then
        error(("string.%s: pattern %q on %d bytes could take about %.0e matching steps (sandbox limit %.0e)")
          :format(name, sub_(p, 1, 40), #s, steps, MATCH_STEPS), 2)
      end
    end
    return f(s, p, ...)
  end
end
-- find's 4th argument (the 2nd after s and p) asks for a plain search.
string.find = bounded("find", string.find, 2)
string.match = bounded("match", string.match)
string.gmatch = bounded("gmatch", string.gmatch)
string.gsub = bounded("gsub", string.gsub)
utf8.len = whole_string(utf8.len)

local function charged_result(f)
  return function(...)
    -- The memory limit stops a bomb inside f; what it did build is charged after.
    local r = f(...)
    if #r > SMALL then charge(#r // 8) end
    return r
  end
end
string.rep = charged_result(string.rep)
string.sub = charged_result(string.sub)

-- Inserting or removing at a position shifts every element after it.
local raw_insert, raw_remove = table.insert, table.remove
local function shifted(t, pos)
  local n = type(t) == "table" and rawlen(t) - (tointeger(pos) or 0) or 0
  if n > SMALL then charge(n) end
end
function table.insert(t, ...)
  if select("#", ...) >= 2 then shifted(t, (...)) end
  return raw_insert(t, ...)
end
function table.remove(t, ...)
  if (...) ~= nil then shifted(t, (...)) end
  return raw_remove(t, ...)
end

local raw_sort = table.sort
function table.sort(t, ...)
  local n = type(t) == "table" and rawlen(t) or 0
  if n > SMALL then charge(n * floor(log2(n, 2))) end
  return raw_sort(t, ...)
end

local function range(t, i, j)
  i = i or 1
  j = j or (type(t) == "table" and rawlen(t) or 0)
  return (tointeger(j) or 0) - (tointeger(i) or 0) + 1
end
local raw_concat, raw_unpack = table.concat, table.unpack
function table.concat(t, sep, i, j)
  local n = range(t, i, j)
  if n > SMALL then charge(n) end
  return raw_concat(t, sep, i, j)
end
function table.unpack(t, i, j)
  local n = range(t, i, j)
  if n > SMALL then charge(n) end
  return raw_unpack(t, i, j)
end

-- table.move's C loop does not allocate when it moves nils, so neither limit would stop
-- table.move({}, 1, 1e12, 1): this version loops in Lua, where the budget counts.
local maxinteger = math.maxinteger
local function integer_arg(v, pos)
  local i = tointeger(v)
  if i == nil then error("bad argument #" .. pos .. " to 'move' (number has no integer representation)", 3) end
  return i
end
function table.move(a1, f, e, t, a2)
  f, e, t = integer_arg(f, 2), integer_arg(e, 3), integer_arg(t, 4)
  if a2 == nil then a2 = a1 end
  if e >= f then
    if not (f > 0 or e < maxinteger + f) then error("too many elements to move", 2) end
    if t > e or t <= f or a1 ~= a2 then
      for k = 0, e - f do a2[t + k] = a1[f + k] end
    else
      for k = e - f, 0, -1 do a2[t + k] = a1[f + k] end
    end
  end
  return a2
end

-- Each script instance gets its own globals table; reads fall back to the shared globals.
local env_meta = { __index = G, __metatable = false }
local function new_env(entity, params)
  return raw_setmetatable({ entity = entity, params = params }, env_meta)
end

-- One call from Rust per script file and frame runs every instance's update. calls[1] names
-- the running instance: the count hook starts a fresh budget when it changes, and after an
-- error the host reads it to know which instance failed.
local function run_updates(envs, first, last, dt)
  for i = first, last do
    local env = envs[i]
    if env then
      calls[1] = i
      local update = env.update
      if update ~= nil then update(dt) end
    end
  end
  calls[1] = 0
end

return run_updates, new_env
