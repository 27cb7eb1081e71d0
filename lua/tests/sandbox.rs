//! Attempted escapes from the script sandbox: blocked globals, metatable tricks, binary chunks,
//! memory bombs, deep recursion and runaway loops. Loops are stopped by the instruction
//! budget, never by a clock, and the tests assert the error, not how long it took.

mod common;

use coal_lua::{build_scene_from_script_with, ErrorKind, Phase, ScriptLimits};
use common::*;

/// Builds `source` as a scene script and returns the error it must fail with.
fn build_err(s: &Scripts, source: &str) -> coal_lua::ScriptError {
    match build(s, source) {
        Ok(_) => panic!("the script should have failed:\n{source}"),
        Err(e) => e,
    }
}

#[test]
fn the_only_globals_are_the_safe_libraries_and_the_scene_api() {
    let s = Scripts::new("surface");
    let (_scene, mut host) = build_ok(
        &s,
        r#"
        -- Every function reachable from the globals, two tables deep.
        local found = {}
        for k, v in pairs(_G) do
          if type(v) == "function" then found[#found + 1] = k
          elseif type(v) == "table" and v ~= _G then
            for k2, v2 in pairs(v) do
              if type(v2) == "function" or type(v2) == "table" then found[#found + 1] = k .. "." .. k2 end
            end
          end
        end
        table.sort(found)
        print(table.concat(found, " "))
        "#,
    );
    let found = log(&mut host).remove(0);
    let expected = "assert assets.cube assets.gltf assets.material assets.obj assets.plane assets.sphere collectgarbage \
        coroutine.close coroutine.create coroutine.isyieldable coroutine.resume coroutine.running \
        coroutine.status coroutine.wrap coroutine.yield error getmetatable input.key_down input.key_pressed \
        input.key_released input.mouse_delta input.mouse_down input.mouse_position input.mouse_pressed \
        input.scroll ipairs load log.debug log.error log.info log.warn math.abs math.acos math.asin \
        math.atan math.atan2 math.ceil math.cos math.cosh math.deg math.exp math.floor math.fmod \
        math.frexp math.ldexp math.log math.log10 math.max math.min math.modf math.pow math.rad \
        math.random math.randomseed math.sin math.sinh math.sqrt math.tan math.tanh math.tointeger \
        math.type math.ult next pairs pcall print quat.from_axis_angle quat.from_euler quat.look_along \
        rawequal rawget rawlen rawset scene.despawn scene.entities scene.environment scene.find \
        scene.find_all scene.set_environment scene.spawn select setmetatable string.byte string.char \
        string.find string.format string.gmatch string.gsub string.len string.lower string.match \
        string.pack string.packsize string.rep string.reverse string.sub string.unpack string.upper \
        table.concat table.insert table.move table.pack table.remove table.sort table.unpack time.delta \
        time.elapsed time.frame tonumber tostring type utf8.char utf8.codepoint utf8.codes utf8.len \
        utf8.offset xpcall";
    let expected: Vec<&str> = expected.split_whitespace().collect();
    assert_eq!(found.split(' ').collect::<Vec<_>>(), expected);
}

#[test]
fn blocked_globals_are_absent_even_through_raw_access() {
    let s = Scripts::new("blocked");
    build_ok(
        &s,
        r#"
        for _, name in ipairs { "io", "os", "package", "require", "debug", "dofile", "loadfile", "warn",
                                "loadstring", "setfenv", "getfenv", "newproxy", "module", "unpack", "jit", "ffi" } do
          assert(_G[name] == nil and rawget(_G, name) == nil, name)
        end
        assert(string.dump == nil and rawget(string, "dump") == nil)
        -- Not hidden behind a metatable either: there is nothing to find.
        assert(getmetatable(_G) == nil and getmetatable(string) == nil and getmetatable(table) == nil)
        setmetatable(_G, { __index = function(_, k) return nil end })
        assert(io == nil and os == nil)
        "#,
    );
}

#[test]
fn the_string_metatable_cannot_be_reached() {
    let s = Scripts::new("string_meta");
    build_ok(
        &s,
        r#"
        assert(getmetatable("") == false)
        assert(("x").dump == nil)
        assert(not pcall(function() return getmetatable("").__index end))
        -- Methods on strings still work, through the wrapped library.
        assert(("abc"):upper() == "ABC" and ("a,b"):find(",") == 2)
        assert(not pcall(setmetatable, "", {}))
        "#,
    );
}

#[test]
fn handle_and_instance_metatables_are_locked() {
    let s = Scripts::new("locked");
    s.write("probe.lua", "function start() assert(getmetatable(_ENV) == false) print('ok') end");
    let (mut scene, mut host) = build_ok(
        &s,
        r#"
        local e = scene.spawn { script = "probe.lua" }
        assert(getmetatable(e) == false)
        assert(not pcall(setmetatable, e, {}))
        assert(getmetatable(assets.cube()) == false)
        assert(not pcall(function() e.not_a_field = 1 end))
        "#,
    );
    frame_ok(&mut scene, &mut host);
    assert_eq!(log(&mut host), ["ok"]);
}

#[test]
fn load_compiles_text_only() {
    let s = Scripts::new("binary");
    build_ok(
        &s,
        r#"
        local f, err = load("\27LuaT\0\25\147\r\n\26\n")
        assert(f == nil and err:find("binary"), err)
        f, err = load("\27Lua", "x", "b")
        assert(f == nil and err:find("binary"), err)
        -- A reader function is checked the same way.
        local parts = { "\27Lua", "T" }
        f, err = load(function() return table.remove(parts, 1) end, "reader", "bt")
        assert(f == nil and err:find("binary"), err)
        -- Text chunks load whatever mode is asked for, with the environment argument kept.
        assert(load("return 1 + 1", "t", "b")() == 2)
        assert(load("return x", "env", "t", { x = 7 })() == 7)
        assert(not pcall(load("return print", "noenv", "t", nil)), "an explicit nil environment is kept")
        "#,
    );
}

#[test]
fn gc_metamethods_are_refused() {
    let s = Scripts::new("gc");
    let e = build_err(&s, "setmetatable({}, { __gc = function() while true do end end })");
    assert!(e.message.contains("__gc"), "{e}");
    assert_eq!(e.line, Some(1));
}

#[test]
fn collectgarbage_only_reports_the_count() {
    let s = Scripts::new("collect");
    build_ok(
        &s,
        r#"
        assert(collectgarbage("count") > 0)
        for _, opt in ipairs { "collect", "stop", "restart", "step", "incremental", "generational" } do
          assert(not pcall(collectgarbage, opt), opt)
        end
        assert(not pcall(collectgarbage))
        "#,
    );
}

#[test]
fn a_string_rep_memory_bomb_is_a_memory_error_and_the_next_script_runs() {
    let s = Scripts::new("rep_bomb");
    for bomb in [
        "local s = string.rep('x', 1 << 30)",
        "local s = ('x'):rep(100 * 1024 * 1024)",
        "local s = string.rep('ab', 1 << 20) local t = {} for i = 1, 1000 do t[i] = s .. i end",
    ] {
        let e = build_err(&s, bomb);
        assert_eq!(e.kind, ErrorKind::Memory, "{bomb}: {e}");
    }
    let huge = build_err(&s, "local s = string.rep('x', 1 << 62)");
    assert!(huge.message.contains("too large"), "{huge}");
    build_ok(&s, "assert(#string.rep('x', 1000) == 1000)");
}

#[test]
fn a_growing_table_stops_at_the_memory_limit() {
    let s = Scripts::new("table_bomb");
    let limits = ScriptLimits { memory_bytes: 4 << 20, instructions_per_call: u64::MAX / 2, ..limits() };
    let path = s.write("scene.lua", "local t = {} local i = 0 while true do i = i + 1 t[i] = {i} end");
    let e = build_scene_from_script_with(&path, limits).err().expect("the bomb fails");
    assert_eq!(e.kind, ErrorKind::Memory, "{e}");
}

#[test]
fn the_memory_limit_is_settable_per_state() {
    let s = Scripts::new("memory_limit");
    let small = ScriptLimits { memory_bytes: 4 << 20, ..limits() };
    let path = s.write("scene.lua", "local s = string.rep('x', 8 << 20)");
    let e = build_scene_from_script_with(&path, small.clone()).err().expect("8 MiB in a 4 MiB state fails");
    assert_eq!(e.kind, ErrorKind::Memory);
    let path = s.write("scene.lua", "local s = string.rep('x', 1 << 20)");
    assert!(build_scene_from_script_with(&path, small).is_ok());
}

#[test]
fn an_entity_script_out_of_memory_stops_only_itself() {
    let s = Scripts::new("entity_bomb");
    s.write("bomb.lua", "hoard = {} function update() hoard[#hoard + 1] = string.rep('x', 8 << 20) end");
    s.write("fine.lua", "n = 0 function update() n = n + 1 entity:set_position(n, 0, 0) end");
    let (mut scene, mut host) = build_ok(
        &s,
        "scene.spawn { name = 'Bomb', script = 'bomb.lua' } scene.spawn { name = 'Fine', script = 'fine.lua' }",
    );
    let mut memory_errors = 0;
    for _ in 0..12 {
        for e in frame(&mut scene, &mut host).errors {
            assert_eq!(
                (e.kind, e.phase, e.entity),
                (ErrorKind::Memory, Phase::Update, Some(named(&scene, "Bomb")))
            );
            memory_errors += 1;
        }
    }
    assert_eq!(memory_errors, 1, "reported once, then the script is stopped");
    let fine = named(&scene, "Fine");
    assert_eq!(scene.world.get::<&coal_engine::scene::Transform>(fine).unwrap().translation.x, 12.0);
}

#[test]
fn deep_recursion_is_an_error() {
    let s = Scripts::new("recursion");
    let cases = [
        "local function f(n) return 1 + f(n + 1) end f(1)",
        "local t = setmetatable({}, {}) getmetatable(t).__index = function(t, k) return t[k] end local _ = t.x",
        "local function g(s) return (s:gsub('.', g)) end g('ab')",
        "local function h() return tostring(setmetatable({}, { __tostring = h })) end h()",
        "local co co = coroutine.wrap(function() co() end) co()",
    ];
    for case in cases {
        let e = build_err(&s, case);
        assert!(matches!(e.kind, ErrorKind::Runtime | ErrorKind::Memory), "{case}: {e} ({:?})", e.kind);
        let m = e.message.to_lowercase();
        assert!(
            m.contains("stack overflow") || m.contains("memory") || m.contains("cannot resume"),
            "{case}: {m}"
        );
    }
    build_ok(
        &s,
        "local function f(n) if n == 0 then return 0 end return 1 + f(n - 1) end assert(f(150) == 150)",
    );
}

#[test]
fn an_infinite_loop_at_the_top_level_stops_the_build() {
    let s = Scripts::new("loop_top");
    let e = build_err(&s, "local x = 0\nwhile true do\n  x = x + 1\nend");
    assert_eq!((e.kind, e.phase), (ErrorKind::Budget, Phase::Build));
    assert!(e.message.contains("instruction budget"), "{e}");
    assert!(matches!(e.line, Some(2..=4)), "{e}");
}

#[test]
fn an_infinite_loop_in_start_stops_only_that_entity() {
    let s = Scripts::new("loop_start");
    s.write(
        "stuck.lua",
        "function start() while true do end end function update() entity:translate(1, 0, 0) end",
    );
    s.write("mover.lua", "function update() entity:translate(1, 0, 0) end");
    let (mut scene, mut host) = build_ok(
        &s,
        "scene.spawn { name = 'Stuck', script = 'stuck.lua' } scene.spawn { name = 'Mover', script = 'mover.lua' }",
    );
    let first = frame(&mut scene, &mut host);
    assert_eq!(first.errors.len(), 1);
    let e = &first.errors[0];
    assert_eq!((e.kind, e.phase, e.entity), (ErrorKind::Budget, Phase::Start, Some(named(&scene, "Stuck"))));
    assert_eq!(e.script, canonical(&s.dir.join("stuck.lua")));
    frame_ok(&mut scene, &mut host);
    let x =
        |name| scene.world.get::<&coal_engine::scene::Transform>(named(&scene, name)).unwrap().translation.x;
    assert_eq!((x("Stuck"), x("Mover")), (0.0, 2.0));
}

#[test]
fn an_infinite_loop_in_update_stops_only_that_instance_and_the_frame_goes_on() {
    let s = Scripts::new("loop_update");
    // Both entities run the same file; only the one whose parameter says so loops.
    s.write(
        "maybe.lua",
        "function update() if params.stuck then while true do end end entity:translate(1, 0, 0) end",
    );
    let (mut scene, mut host) = build_ok(
        &s,
        r#"
        scene.spawn { name = "A", script = "maybe.lua" }
        scene.spawn { name = "Stuck", script = "maybe.lua", params = { stuck = true } }
        scene.spawn { name = "B", script = "maybe.lua" }
        function update() scene.find("A"):translate(0, 1, 0) end
        "#,
    );
    let first = frame(&mut scene, &mut host);
    assert_eq!(first.errors.len(), 1, "{:?}", first.errors);
    assert_eq!(
        (first.errors[0].kind, first.errors[0].entity),
        (ErrorKind::Budget, Some(named(&scene, "Stuck")))
    );
    for _ in 0..2 {
        frame_ok(&mut scene, &mut host);
    }
    let t =
        |name| scene.world.get::<&coal_engine::scene::Transform>(named(&scene, name)).unwrap().translation;
    assert_eq!((t("A").x, t("A").y, t("B").x, t("Stuck").x), (3.0, 3.0, 3.0, 0.0));
}

#[test]
fn catching_the_budget_error_does_not_let_a_loop_go_on() {
    let s = Scripts::new("catch_budget");
    let loops = [
        "while true do pcall(function() while true do end end) end",
        "while true do xpcall(function() while true do end end, function(e) return e end) end",
        "while true do coroutine.resume(coroutine.create(function() while true do end end)) end",
        "while true do pcall(coroutine.wrap(function() while true do end end)) end",
        "while true do load(function() while true do end end) end",
        "xpcall(error, function() while true do end end)",
        "error(setmetatable({}, { __tostring = function() while true do end end }))",
        "local co = coroutine.create(function() local x <close> = setmetatable({}, { __close = function() while true do end end }) coroutine.yield() end) coroutine.resume(co) while true do coroutine.close(co) end",
    ];
    for case in loops {
        let e = build_err(&s, case);
        assert!(
            e.kind == ErrorKind::Budget || e.message.contains("error in error handling"),
            "{case}: {e} ({:?})",
            e.kind
        );
    }
}

#[test]
fn loops_inside_coroutines_are_counted() {
    let s = Scripts::new("coroutine_loop");
    let e = build_err(&s, "coroutine.wrap(function() while true do end end)()");
    assert_eq!(e.kind, ErrorKind::Budget, "{e}");
    let e = build_err(&s, "local co = coroutine.wrap(function() while true do coroutine.yield() end end) while true do co() end");
    assert_eq!(e.kind, ErrorKind::Budget, "{e}");
}

#[test]
fn library_loops_in_c_are_charged_to_the_budget() {
    let s = Scripts::new("charged");
    for case in [
        // Moving nils allocates nothing, so only the budget can stop it.
        "table.move({}, 1, 1 << 40, 1, {})",
        "local t = {} for i = 1, 100000 do t[i] = i end while true do table.sort(t) end",
        "local t = {} for i = 1, 100000 do t[i] = 'x' end while true do table.concat(t) end",
        "local s = string.rep('x', 1 << 20) while true do s:upper() end",
        "local s = string.rep('x', 1 << 20) while true do local _ = s:sub(2) end",
    ] {
        let e = build_err(&s, case);
        assert_eq!(e.kind, ErrorKind::Budget, "{case}: {e}");
    }
    build_ok(
        &s,
        r#"
        local t = table.move({1, 2, 3}, 1, 3, 2)
        assert(t[1] == 1 and t[2] == 1 and t[3] == 2 and t[4] == 3)
        local u = table.move({1, 2, 3}, 2, 3, 1, {})
        assert(u[1] == 2 and u[2] == 3 and u[3] == nil)
        local v = {} for i = 1, 1000 do table.insert(v, 1, i) end
        assert(#v == 1000 and table.remove(v, 1) == 1000 and table.remove(v) == 1)
        "#,
    );
}

#[test]
fn the_instruction_budget_is_settable_and_fresh_for_every_call() {
    let s = Scripts::new("budget");
    let tight = ScriptLimits { instructions_per_call: 200_000, ..limits() };
    let path = s.write("scene.lua", "for i = 1, 1000000 do end");
    let e = build_scene_from_script_with(&path, tight.clone()).err().expect("over budget");
    assert!(e.message.contains("200000"), "{e}");
    // Every entity's update gets its own budget: 50 instances each using about half of it
    // run without error, frame after frame.
    s.write("half.lua", "function update() for i = 1, 30000 do end end");
    let path = s.write("scene.lua", "for i = 1, 50 do scene.spawn { script = 'half.lua' } end");
    let (mut scene, mut host) = build_scene_from_script_with(&path, tight).expect("builds");
    for _ in 0..3 {
        frame_ok(&mut scene, &mut host);
    }
}

#[test]
fn errors_carry_the_file_the_line_and_a_traceback() {
    let s = Scripts::new("error_location");
    s.write(
        "broken.lua",
        "local function helper(e)\n  e:set_position(nil, 0, 0)\nend\nfunction update()\n  helper(entity)\nend\n",
    );
    s.write("throws.lua", "function update()\n\n  error('custom failure')\nend\n");
    let (mut scene, mut host) = build_ok(
        &s,
        "scene.spawn { name = 'Broken', script = 'broken.lua' } scene.spawn { name = 'Throws', script = 'throws.lua' }",
    );
    let mut errors = frame(&mut scene, &mut host).errors;
    errors.sort_by_key(|e| e.script.clone());
    assert_eq!(errors.len(), 2, "{errors:?}");
    let api = &errors[0];
    assert_eq!(api.script, canonical(&s.dir.join("broken.lua")));
    assert_eq!((api.line, api.kind, api.phase), (Some(2), ErrorKind::Runtime, Phase::Update));
    assert!(api.message.contains("set_position"), "{api}");
    assert!(api.traceback.contains("broken.lua:5"), "{}", api.traceback);
    assert_eq!(api.entity, Some(named(&scene, "Broken")));
    let custom = &errors[1];
    assert_eq!((custom.line, custom.message.as_str()), (Some(3), "custom failure"));
    assert!(custom.traceback.contains("throws.lua:3: in local 'update'"), "{}", custom.traceback);
    assert!(!custom.traceback.contains("coal sandbox"), "{}", custom.traceback);
    assert!(custom.to_string().starts_with(&format!("{}:3: custom failure", custom.script.display())));

    let syntax = build_err(&s, "local x = 1\nlocal = 2\n");
    assert_eq!((syntax.kind, syntax.phase, syntax.line), (ErrorKind::Syntax, Phase::Load, Some(2)));
}

#[test]
fn a_missing_script_file_is_an_error_of_that_entity_only() {
    let s = Scripts::new("missing");
    s.write("mover.lua", "function update() entity:translate(1, 0, 0) end");
    let (mut scene, mut host) = build_ok(
        &s,
        "scene.spawn { script = 'nowhere.lua' } scene.spawn { name = 'Mover', script = 'mover.lua' }",
    );
    let errors = frame(&mut scene, &mut host).errors;
    assert_eq!(errors.len(), 1);
    assert_eq!((errors[0].kind, errors[0].phase), (ErrorKind::Io, Phase::Load));
    assert!(frame(&mut scene, &mut host).errors.is_empty(), "reported once");
    let mover = named(&scene, "Mover");
    assert_eq!(scene.world.get::<&coal_engine::scene::Transform>(mover).unwrap().translation.x, 2.0);
}

#[test]
fn script_code_never_runs_while_the_budget_error_has_hooks_off() {
    let s = Scripts::new("hooks_off");
    let cases = [
        // The message handler of the budget's own error.
        "xpcall(function() while true do end end, function() while true do end end)",
        "xpcall(error, function() while true do end end)",
        // __close handlers of the function the budget stopped, on the main thread and in
        // coroutines.
        "local x <close> = setmetatable({}, { __close = function() while true do end end }) while true do end",
        "local f = coroutine.wrap(function() local x <close> = setmetatable({}, { __close = function() while true do end end }) while true do end end) f()",
        "co = coroutine.create(function() local x <close> = setmetatable({}, { __close = function() while true do end end }) while true do end end) pcall(coroutine.resume, co)",
    ];
    for case in cases {
        let e = build_err(&s, case);
        assert!(e.kind == ErrorKind::Budget || e.message.contains("error in error handling"), "{case}: {e}");
    }
    // A stopped coroutine left in the globals every instance of a file shares cannot be closed
    // by another instance's later call either.
    s.write(
        "share.lua",
        r#"
        function update()
          if params.closer then
            if _G.shared_co then print(coroutine.close(_G.shared_co)) end
          else
            _G.shared_co = coroutine.create(function()
              local x <close> = setmetatable({}, { __close = function() while true do end end })
              while true do end
            end)
            coroutine.resume(_G.shared_co)
          end
        end
        "#,
    );
    let (mut scene, mut host) = build_ok(
        &s,
        "scene.spawn { script = 'share.lua' } scene.spawn { script = 'share.lua', params = { closer = true } }",
    );
    let errors = frame(&mut scene, &mut host).errors;
    assert_eq!(errors.len(), 1, "{errors:?}");
    assert_eq!(errors[0].kind, ErrorKind::Budget);
    assert_eq!(log(&mut host), ["false\tthe coroutine was stopped by the instruction budget"]);
}

#[test]
fn wrapped_coroutines_still_work() {
    let s = Scripts::new("wrap");
    build_ok(
        &s,
        r#"
        local gen = coroutine.wrap(function() for i = 1, 3 do coroutine.yield(i) end end)
        assert(gen() == 1 and gen() == 2 and gen() == 3)
        local closed = false
        local bad = coroutine.wrap(function() local x <close> = setmetatable({}, { __close = function() closed = true end }) error("boom") end)
        local ok, err = pcall(bad)
        assert(not ok and err:find("boom") and closed, tostring(err))
        "#,
    );
}

#[test]
fn pathological_patterns_are_refused_before_the_matcher_runs() {
    let s = Scripts::new("patterns");
    // Backtracking in C would take minutes: refused at once, naming the function.
    for case in [
        r#"local _ = ("a"):rep(200000):find(".-b")"#,
        r#"local _ = string.match(("a"):rep(300), ".-.-.-.-b")"#,
        r#"for _ in ("a"):rep(100000):gmatch("a*a*b") do end"#,
        r#"local _ = ("a"):rep(5000):gsub("(.-)(.-)x", "")"#,
    ] {
        let e = build_err(&s, case);
        assert!(e.message.contains("matching steps"), "{case}: {e}");
    }
    // Linear searches on long strings, and ordinary patterns on ordinary strings, still work.
    let (_scene, mut host) = build_ok(
        &s,
        r#"
        local long = ("a"):rep(200000) .. "b"
        assert(long:find("b", 1, true) == 200001)
        assert(long:find("ab") == 200000)
        -- One repetition is quadratic at worst: fine on thousands of bytes, refused on 200k.
        assert((("a"):rep(5000) .. "b"):find("a+b") == 1)
        assert(not pcall(string.find, long, "a+b"))
        local k, v = ("width = 640"):match("^(%w+)%s*=%s*(%w+)$")
        assert(k == "width" and v == "640")
        assert(select(2, ("x-y-z"):gsub("%-", "+")) == 2)
        print("ok")
        "#,
    );
    assert_eq!(log(&mut host), ["ok"]);
}
