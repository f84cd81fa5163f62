//! Rejections: each unsupported or invalid input gives a located error (file:line:column,
//! element path) that says what is wrong; several problems of one file are reported together.

fn err(xml: &str) -> mjcf::MjcfError {
    match mjcf::parse_str(xml, ".", "t.xml") {
        Ok(_) => panic!("accepted:\n{xml}"),
        Err(e) => e,
    }
}

/// Asserts one diagnostic has this line, path and message part.
fn has(e: &mjcf::MjcfError, line: usize, path: &str, msg: &str) {
    let found = e.diagnostics().iter().any(|d| {
        d.file == "t.xml"
            && d.line == line
            && d.column > 0
            && d.path == path
            && d.message.contains(msg)
    });
    assert!(
        found,
        "no diagnostic at line {line}, path {path:?}, containing {msg:?}; got:\n{e}"
    );
}

const BODY: &str = "<body name=\"a\" pos=\"0 0 1\"><joint name=\"j\"/><geom size=\"0.1\"/></body>";

fn model(world: &str, rest: &str) -> String {
    format!("<mujoco>\n<worldbody>\n{world}\n</worldbody>\n{rest}\n</mujoco>\n")
}

#[test]
fn unsupported_dynamics_are_rejected_with_their_element() {
    let e = err(&model(
        BODY,
        "<tendon>\n<fixed name=\"t\"><joint joint=\"j\" coef=\"1\"/></fixed>\n</tendon>",
    ));
    has(
        &e,
        6,
        "tendon/fixed[t]",
        "tendons (<tendon><fixed>) are not supported",
    );
    let e = err(&model(BODY, "<equality>\n<weld body1=\"a\"/>\n</equality>"));
    has(&e, 6, "equality/weld[0]", "equality constraints");
    let e = err(&model(
        BODY,
        "<actuator>\n<position joint=\"j\" kp=\"10\"/>\n</actuator>",
    ));
    has(
        &e,
        6,
        "actuator/position[0]",
        "<position> actuators are not supported",
    );
    let e = err(&model(
        BODY,
        "<actuator>\n<general joint=\"j\" biastype=\"affine\"/>\n</actuator>",
    ));
    has(&e, 6, "actuator/general[0]", "is not a motor");
    let e = err(&model(
        BODY,
        "<contact>\n<pair geom1=\"x\" geom2=\"y\"/>\n</contact>",
    ));
    has(&e, 6, "contact/pair[0]", "explicit contact pairs");
    let e = err("<mujoco>\n<compiler coordinate=\"global\"/>\n</mujoco>");
    has(&e, 2, "compiler", "mj_saveLastXML");
    let e = err(&model(
        "<body>\n<geom type=\"mesh\" mesh=\"m\"/>\n</body>",
        "",
    ));
    has(&e, 4, "worldbody/body[0]/geom[0]", "mesh");
    let e = err(&model("<body>\n<frame/>\n</body>", ""));
    has(
        &e,
        4,
        "worldbody/body[0]/frame[0]",
        "<frame> inside bodies is not supported",
    );
}

#[test]
fn invalid_values_name_the_attribute() {
    let e = err(&model(
        "<body name=\"b\">\n  <geom name=\"g\" type=\"capsule\" size=\"0.1\" pos=\"1 0 0\" fromto=\"0 0 0 1 0 0\"/>\n</body>",
        "",
    ));
    has(&e, 4, "worldbody/body[b]/geom[g]", "both pos and fromto");
    let e = err(&model(
        "<body quat=\"0 0 0 0\">\n<geom size=\"1\"/>\n</body>",
        "",
    ));
    has(&e, 3, "worldbody/body[0]", "zero quaternion");
    let e = err(&model(
        "<body>\n<joint range=\"1 0\" limited=\"true\"/>\n<geom size=\"1\"/>\n</body>",
        "",
    ));
    has(
        &e,
        4,
        "worldbody/body[0]/joint[0]",
        "range[0] must be smaller than range[1]",
    );
    let e = err(&model("<body>\n<geom size=\"abc\"/>\n</body>", ""));
    has(&e, 4, "worldbody/body[0]/geom[0]", "'abc' is not a number");
    let e = err(&model("<body>\n<geom size=\"nan\"/>\n</body>", ""));
    has(&e, 4, "worldbody/body[0]/geom[0]", "not a finite number");
    let e = err(&model("<body>\n<geom sise=\"1\"/>\n</body>", ""));
    has(
        &e,
        4,
        "worldbody/body[0]/geom[0]",
        "unknown or unsupported attribute 'sise'",
    );
    let e = err(&model(
        "<body>\n<geom size=\"1\" class=\"nope\"/>\n</body>",
        "",
    ));
    has(
        &e,
        4,
        "worldbody/body[0]/geom[0]",
        "unknown default class 'nope'",
    );
    let e = err(&model(
        "<body>\n<joint type=\"rotary\"/>\n<geom size=\"1\"/>\n</body>",
        "",
    ));
    has(
        &e,
        4,
        "worldbody/body[0]/joint[0]",
        "'rotary' is not one of 'free', 'ball', 'slide', 'hinge'",
    );
    let e = err(
        "<mujoco>\n<compiler autolimits=\"false\"/>\n<worldbody><body><joint range=\"-1 1\"/><geom size=\"1\"/></body></worldbody>\n</mujoco>",
    );
    has(
        &e,
        3,
        "worldbody/body[0]/joint[0]",
        "set compiler autolimits",
    );
}

#[test]
fn references_and_structure_are_checked() {
    let e = err(&model(
        "<body name=\"a\">\n<joint name=\"j\"/><geom size=\"1\" material=\"steel\"/>\n</body>",
        "<actuator>\n<motor joint=\"k\"/>\n</actuator>",
    ));
    has(
        &e,
        4,
        "worldbody/body[a]/geom[0]",
        "there is no material named 'steel'",
    );
    has(&e, 8, "actuator/motor[0]", "no joint named 'k'");
    // Reported in document order, though the material is resolved at the end.
    assert_eq!(e.diagnostics()[0].line, 4, "{e}");
    let e = err(&model(
        BODY,
        "<sensor>\n<jointpos joint=\"nope\"/>\n</sensor>",
    ));
    has(
        &e,
        6,
        "sensor/jointpos[0]",
        "there is no joint named 'nope'",
    );
    let e = err(&model(BODY, "<keyframe>\n<key qpos=\"0 0\"/>\n</keyframe>"));
    has(
        &e,
        6,
        "keyframe/key[0]",
        "keyframe qpos has 2 values, the model needs 1",
    );
    let e = err(&model(
        "<body name=\"a\">\n<geom size=\"1\"/>\n</body>\n<body name=\"a\">\n<geom size=\"1\"/>\n</body>",
        "",
    ));
    has(&e, 6, "worldbody/body[a]", "repeated body name 'a'");
    let e = err(&model(
        "<body name=\"a\">\n<body name=\"b\">\n<freejoint/>\n<geom size=\"1\"/>\n</body>\n</body>",
        "",
    ));
    has(
        &e,
        4,
        "worldbody/body[a]/body[b]",
        "free joint can only be used in a top-level body",
    );
    let e = err(&model("<body name=\"a\">\n<joint/>\n</body>", ""));
    has(&e, 3, "worldbody/body[a]", "mass and inertia are zero");
    let e = err(&model(
        "<body name=\"a\">\n<joint/>\n<geom type=\"plane\" size=\"1 1 1\"/>\n<geom size=\"1\"/>\n</body>",
        "",
    ));
    has(
        &e,
        5,
        "worldbody/body[a]/geom[0]",
        "plane geom is only allowed in static bodies",
    );
}

#[test]
fn several_problems_are_reported_together_in_order() {
    let xml = model(
        "<body name=\"a\">\n<geom size=\"-1\"/>\n<joint axis=\"0 0 0\"/>\n<geom sise=\"1\"/>\n</body>",
        "",
    );
    let e = err(&xml);
    let lines: Vec<usize> = e.diagnostics().iter().map(|d| d.line).collect();
    assert!(lines.len() >= 3, "{e}");
    has(
        &e,
        4,
        "worldbody/body[a]/geom[0]",
        "size[0] of a sphere geom must be positive",
    );
    has(
        &e,
        5,
        "worldbody/body[a]/joint[0]",
        "joint axis is too short",
    );
    has(
        &e,
        6,
        "worldbody/body[a]/geom[1]",
        "unknown or unsupported attribute 'sise'",
    );
    // Display: one `file:line:col: path: message` per line.
    let text = e.to_string();
    assert!(text.lines().all(|l| l.starts_with("t.xml:")), "{text}");
}

#[test]
fn errors_in_default_classes_point_at_the_default() {
    let xml = "<mujoco>\n<default>\n  <geom friction=\"x\"/>\n</default>\n<worldbody>\n<geom size=\"1\"/>\n<geom size=\"2\"/>\n</worldbody>\n</mujoco>";
    let e = err(xml);
    // Reported once, at the class's attribute, though two geoms use it.
    assert_eq!(e.diagnostics().len(), 1, "{e}");
    has(&e, 3, "worldbody/geom[0]", "'x' is not a number");
    assert_eq!(e.diagnostics()[0].column, 9);
}

#[test]
fn missing_files_are_io_errors() {
    let e = mjcf::parse_file("/nonexistent/robot.xml").unwrap_err();
    assert!(matches!(e, mjcf::MjcfError::Io { .. }));
    assert!(e.to_string().contains("/nonexistent/robot.xml"));
    let e = err(
        "<mujoco>\n<asset><hfield name=\"h\" size=\"1 1 1 1\" file=\"nope.png\"/></asset>\n</mujoco>",
    );
    has(&e, 2, "asset/hfield[h]", "nope.png");
}
