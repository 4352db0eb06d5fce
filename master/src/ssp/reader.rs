//! Reading an `.ssp` file, which may come from anyone: every refusal names the file and the
//! element (archive entry, component, connector, connection, parameter) and leaves nothing on
//! disk (the unpacked archive is a temporary folder, removed when the read fails).
//!
//! The SSD is checked whole before any unit is loaded (loading a unit runs its library's code):
//! UTF-8, well-formed, its root, the required attributes, each component's source inside the
//! archive, each connector's and parameter's type element. Then each unit is loaded and the
//! SSD is checked against it: the connectors' declared types, the connections (through
//! [`System::connect`]) and the parameter values (through [`System::set_parameter`], after
//! their element type is checked against the variable's).
//!
//! What the reader does not use is ignored, wherever the standard allows it (geometry,
//! annotations other than OMSimulator's fixed step, units, signal dictionary references, the
//! connectors' `kind`, the enumerations' items): a file another tool wrote reads as long as
//! what we run is sound.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::{
    ConnectorType, Element, FMU_TYPE, SSD_NAME, Ssd, SsdComponent, SsdConnection, SsdConnector,
    SsdSystem, SspExperiment, SspSystem, SsvParameter, SsvValue, oms_step_size, ssp_error,
};
use crate::archive::{Unpacked, unsafe_name};
use crate::describe::VariableType;
use crate::error::{Error, Result};
use crate::fmu::Fmu;
use crate::system::System;

/// The largest `SystemStructure.ssd` read. A system of a thousand units with a hundred
/// connectors each takes a few MiB; anything past this is refused before it is parsed.
const MAX_SSD_BYTES: u64 = 64 << 20;

/// The local name of the SSD's root element.
const ROOT: &str = "SystemStructureDescription";

/// An error about `element` of the SSP at `path`, caused by `cause`.
fn within(path: &Path, element: &str) -> impl FnOnce(Error) -> Error {
    let (path, element) = (path.to_owned(), element.to_owned());
    move |cause| Error::SspElement {
        path,
        element,
        cause: Box::new(cause),
    }
}

/// Reads an `.ssp` file (or an unpacked folder): loads every component's unit, wires the
/// connections and binds the inline parameter values.
pub fn read(path: &Path) -> Result<SspSystem> {
    // Zip-slip entries, symbolic links and bombs are refused here, naming the entry.
    // Each unit's source file is in the unpacked `.ssp`: every unit loaded from it keeps it
    // (messages name those files, and `write` packs them again).
    let files = Arc::new(Unpacked::open(path)?);
    let ssd = parse(path, &ssd_bytes(path, files.root())?)?;
    let checked = check(&ssd).map_err(|message| ssp_error(path, message))?;
    let default = ssd.default_experiment.as_ref();
    let experiment = SspExperiment {
        start_time: parse_time(path, default.and_then(|d| d.start_time.as_deref()))?,
        stop_time: parse_time(path, default.and_then(|d| d.stop_time.as_deref()))?,
        step_size: oms_step_size(path, checked.system)?,
    };
    let sources = checked
        .components
        .iter()
        .map(|c| {
            component_file(files.root(), &c.source).map_err(|reason| {
                ssp_error(
                    path,
                    format!("{}: source `{}` refused: {reason}", label(c), c.source),
                )
            })
        })
        .collect::<Result<Vec<_>>>()?;

    let mut system = System::new(&checked.system.name);
    for (component, source) in checked.components.iter().zip(sources) {
        let fmu = Fmu::load_within(&source, Arc::clone(&files))
            .map_err(within(path, &label(component)))?;
        check_connectors(path, component, &fmu)?;
        system
            .add_instance(&component.name, fmu)
            .map_err(within(path, &label(component)))?;
    }
    for (connection, from, to) in &checked.connections {
        system
            .connect(from, to)
            .map_err(within(path, &connection_label(connection)))?;
    }
    for component in &checked.components {
        bind_parameters(path, &mut system, component)?;
    }
    Ok(SspSystem { system, experiment })
}

fn parse_time(path: &Path, text: Option<&str>) -> Result<Option<f64>> {
    text.map(|t| {
        model_description::parse_double(t)
            .map_err(|e| ssp_error(path, format!("DefaultExperiment: {e}")))
    })
    .transpose()
}

/// The bytes of `SystemStructure.ssd` in the unpacked SSP at `root`.
fn ssd_bytes(path: &Path, root: &Path) -> Result<Vec<u8>> {
    let ssd_path = root.join(SSD_NAME);
    let io = |source| Error::Io {
        path: ssd_path.clone(),
        source,
    };
    let metadata = match std::fs::metadata(&ssd_path) {
        Ok(metadata) => metadata,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(ssp_error(path, format!("no {SSD_NAME}")));
        }
        Err(e) => return Err(io(e)),
    };
    if !metadata.is_file() {
        return Err(ssp_error(path, format!("{SSD_NAME} is not a file")));
    }
    if metadata.len() > MAX_SSD_BYTES {
        return Err(ssp_error(
            path,
            format!(
                "{SSD_NAME} is {} bytes, more than the limit of {MAX_SSD_BYTES}",
                metadata.len()
            ),
        ));
    }
    std::fs::read(&ssd_path).map_err(io)
}

/// The SSD of the SSP at `path` (named in errors) from the bytes of its `SystemStructure.ssd`.
fn parse(path: &Path, bytes: &[u8]) -> Result<Ssd> {
    let invalid = |message: String| ssp_error(path, format!("{SSD_NAME}: {message}"));
    let xml = model_description::utf8_text(bytes).map_err(|e| {
        invalid(match e {
            model_description::Error::NotUtf8 { offset, reason } => {
                format!("not UTF-8 (at byte {offset}): {reason}; SSP files are read as UTF-8")
            }
            other => other.to_string(),
        })
    })?;
    check_document(xml).map_err(invalid)?;
    quick_xml::de::from_str(xml).map_err(|e| invalid(deserialize_message(e)))
}

/// Checks that `xml` is well-formed with the root `SystemStructureDescription` (of any
/// prefix): quick-xml's deserializer looks at neither the root's name nor what lies past the
/// elements it reads.
fn check_document(xml: &str) -> std::result::Result<(), String> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(xml);
    let (mut depth, mut roots, mut stray_text) = (0usize, 0usize, false);
    loop {
        let event = reader.read_event().map_err(|e| {
            format!(
                "not well-formed XML (at byte {}): {e}",
                reader.error_position()
            )
        })?;
        let opens = matches!(event, Event::Start(_));
        match event {
            Event::Start(e) | Event::Empty(e) if depth == 0 => {
                let name = String::from_utf8_lossy(e.name().as_ref()).into_owned();
                if roots > 0 {
                    return Err(format!(
                        "not well-formed XML: a second root element <{name}>"
                    ));
                }
                if e.local_name().as_ref() != ROOT.as_bytes() {
                    return Err(format!("the root element is <{name}>, not <ssd:{ROOT}>"));
                }
                roots += 1;
                depth += usize::from(opens);
            }
            Event::Start(_) => depth += 1,
            Event::End(_) => depth = depth.saturating_sub(1),
            Event::Text(text) if depth == 0 => {
                stray_text |= !text.iter().all(u8::is_ascii_whitespace);
            }
            Event::Eof => break,
            _ => {}
        }
    }
    if roots == 0 {
        return Err(format!(
            "holds no element: it must have the root <ssd:{ROOT}>"
        ));
    }
    if depth > 0 {
        return Err(format!(
            "not well-formed XML: the text ends before {depth} element(s) are closed"
        ));
    }
    if stray_text {
        return Err("not well-formed XML: text outside the root element".into());
    }
    Ok(())
}

/// What serde's message about an element the SSD lacks or repeats means in XML terms.
fn deserialize_message(error: quick_xml::DeError) -> String {
    let text = error.to_string();
    let field = |prefix: &str| {
        text.strip_prefix(prefix)
            .and_then(|rest| rest.strip_suffix('`'))
            .map(str::to_owned)
    };
    if let Some(name) = field("missing field `") {
        return match name.strip_prefix('@') {
            Some(attribute) => format!("an element lacks its required attribute `{attribute}`"),
            None => format!("an element lacks its required child <{name}>"),
        };
    }
    if let Some(name) = field("duplicate field `") {
        return format!("the element <{name}> is repeated where only one is allowed");
    }
    if text.trim().is_empty() {
        return format!("unreadable: {error:?}");
    }
    text
}

/// How messages name a component (one without a name is refused by its place, by `check`).
fn label(component: &SsdComponent) -> String {
    format!("component `{}`", component.name)
}

/// How messages name a connection: ``connection `a.x -> b.y` ``.
fn connection_label(connection: &SsdConnection) -> String {
    format!("connection {}", connection_ends(connection))
}

/// A connection's ends, `` `a.x -> b.y` ``: a connector of the system itself without the
/// element, a missing connector as `?`.
fn connection_ends(connection: &SsdConnection) -> String {
    let end = |element: &Option<String>, connector: &str| {
        let connector = if connector.is_empty() { "?" } else { connector };
        match element {
            Some(element) => format!("{element}.{connector}"),
            None => connector.to_owned(),
        }
    };
    format!(
        "`{} -> {}`",
        end(&connection.start_element, &connection.start_connector),
        end(&connection.end_element, &connection.end_connector)
    )
}

/// That `what` lacks its required `attribute`.
fn missing(what: &str, attribute: &str) -> String {
    format!("{what} has no `{attribute}` attribute")
}

/// What an SSD asks for, checked as far as that needs no unit.
struct Checked<'a> {
    system: &'a SsdSystem,
    components: Vec<&'a SsdComponent>,
    /// Each connection with its ends, `instance.variable`.
    connections: Vec<(&'a SsdConnection, String, String)>,
}

/// Checks what the SSD asks for as far as that needs no unit.
fn check(ssd: &Ssd) -> std::result::Result<Checked<'_>, String> {
    let root = format!("{SSD_NAME}: the root element <ssd:{ROOT}>");
    for (attribute, value) in [("version", &ssd.version), ("name", &ssd.name)] {
        if value.is_empty() {
            return Err(missing(&root, attribute));
        }
    }
    let Some(system) = &ssd.system else {
        return Err(format!("{SSD_NAME}: no <ssd:System> element"));
    };
    if system.name.is_empty() {
        return Err(missing(&format!("{SSD_NAME}: the <ssd:System>"), "name"));
    }
    let mut components: Vec<&SsdComponent> = Vec::new();
    for element in system.elements.iter().flat_map(|e| &e.elements) {
        let component = match element {
            Element::Component(component) => component,
            Element::System { name } => {
                return Err(format!(
                    "nested system `{name}` (an ssd:System in ssd:Elements): not supported"
                ));
            }
            Element::Other => continue,
        };
        check_component(component, &components)?;
        components.push(component);
    }
    let mut connections = Vec::new();
    for (k, connection) in system
        .connections
        .iter()
        .flat_map(|c| &c.connections)
        .enumerate()
    {
        for (attribute, value) in [
            ("startConnector", &connection.start_connector),
            ("endConnector", &connection.end_connector),
        ] {
            if value.is_empty() {
                let place = format!("connection {} ({})", k + 1, connection_ends(connection));
                return Err(missing(&place, attribute));
            }
        }
        let (Some(start), Some(end)) = (&connection.start_element, &connection.end_element) else {
            return Err(format!(
                "{}: connectors of the system itself are not supported",
                connection_label(connection)
            ));
        };
        connections.push((
            connection,
            format!("{start}.{}", connection.start_connector),
            format!("{end}.{}", connection.end_connector),
        ));
    }
    Ok(Checked {
        system,
        components,
        connections,
    })
}

/// Checks one component, `earlier` ones before it, as far as that needs no unit.
fn check_component(
    component: &SsdComponent,
    earlier: &[&SsdComponent],
) -> std::result::Result<(), String> {
    if component.name.is_empty() {
        return Err(missing(&format!("component {}", earlier.len() + 1), "name"));
    }
    let label = label(component);
    if component.name.contains('.') {
        return Err(format!(
            "{label}: a `.` in the name is not supported (it separates component and \
             connector here)"
        ));
    }
    if earlier.iter().any(|c| c.name == component.name) {
        return Err(format!("{label} is declared twice"));
    }
    if let Some(kind) = &component.kind
        && kind != FMU_TYPE
    {
        return Err(format!("{label} has type `{kind}`, not {FMU_TYPE}"));
    }
    if component.source.is_empty() {
        return Err(missing(&label, "source"));
    }
    for (j, connector) in component
        .connectors
        .iter()
        .flat_map(|c| &c.connectors)
        .enumerate()
    {
        if connector.name.is_empty() {
            return Err(missing(&format!("{label}: connector {}", j + 1), "name"));
        }
        connector_type(connector).map_err(|e| format!("{label}: {e}"))?;
    }
    for binding in component
        .parameter_bindings
        .iter()
        .flat_map(|b| &b.bindings)
    {
        if binding.source.is_some() {
            return Err(format!(
                "{label}: parameter files (ssd:ParameterBinding source) are not supported"
            ));
        }
        let parameters = binding
            .values
            .iter()
            .flat_map(|v| &v.set.parameters.parameters);
        for (j, parameter) in parameters.enumerate() {
            if parameter.name.is_empty() {
                return Err(missing(&format!("{label}: parameter {}", j + 1), "name"));
            }
            parameter_value(parameter).map_err(|e| format!("{label}: {e}"))?;
        }
    }
    Ok(())
}

/// The type a connector declares, if any (`ssd:ConnectorGeometry` and annotations beside it
/// are ignored).
fn connector_type(connector: &SsdConnector) -> std::result::Result<Option<&ConnectorType>, String> {
    let mut types = connector
        .children
        .iter()
        .filter(|c| !matches!(c, ConnectorType::Other));
    let ty = types.next();
    if types.next().is_some() {
        return Err(format!(
            "connector `{}` declares more than one type",
            connector.name
        ));
    }
    if let Some(ConnectorType::Binary) = ty {
        return Err(format!(
            "connector `{}`: ssc:Binary is not supported (FMI 2.0 has no binary variables)",
            connector.name
        ));
    }
    Ok(ty)
}

/// A parameter's one value element and its text.
fn parameter_value(parameter: &SsvParameter) -> std::result::Result<(&SsvValue, &str), String> {
    let name = &parameter.name;
    let values: Vec<&SsvValue> = parameter
        .children
        .iter()
        .filter(|c| !matches!(c, SsvValue::Other))
        .collect();
    let [value] = values[..] else {
        return Err(format!(
            "parameter `{name}` has {} values; it must hold one: ssv:Real, ssv:Integer, \
             ssv:Boolean, ssv:String or ssv:Enumeration",
            values.len()
        ));
    };
    let text = match value {
        SsvValue::Real { value }
        | SsvValue::Integer { value }
        | SsvValue::Boolean { value }
        | SsvValue::String { value }
        | SsvValue::Enumeration { value } => value.as_deref(),
        SsvValue::Binary | SsvValue::Other => {
            return Err(format!(
                "parameter `{name}`: ssv:Binary values are not supported"
            ));
        }
    };
    let place = format!("parameter `{name}`: its ssv:{}", value.name());
    let text = text.ok_or_else(|| missing(&place, "value"))?;
    Ok((value, text))
}

impl ConnectorType {
    fn name(&self) -> &'static str {
        match self {
            Self::Real => "Real",
            Self::Integer => "Integer",
            Self::Boolean => "Boolean",
            Self::String => "String",
            Self::Enumeration { .. } => "Enumeration",
            Self::Binary => "Binary",
            Self::Other => "no type",
        }
    }

    /// Whether a variable of type `ty` may have this connector type (an enumeration's name is
    /// the SSD's own, which another tool may spell otherwise: only the kind is compared).
    fn declares(&self, ty: &VariableType) -> bool {
        self.name() == ty.name()
    }
}

impl SsvValue {
    fn name(&self) -> &'static str {
        match self {
            Self::Real { .. } => "Real",
            Self::Integer { .. } => "Integer",
            Self::Boolean { .. } => "Boolean",
            Self::String { .. } => "String",
            Self::Enumeration { .. } => "Enumeration",
            Self::Binary => "Binary",
            Self::Other => "no value",
        }
    }

    /// Whether this value element may bind a variable of type `ty`. An enumeration may be
    /// bound by its item's value too (`ssv:Integer`, as our writer and OMSimulator do).
    fn binds(&self, ty: &VariableType) -> bool {
        matches!(
            (self, ty),
            (Self::Real { .. }, VariableType::Real)
                | (
                    Self::Integer { .. },
                    VariableType::Integer | VariableType::Enumeration(_)
                )
                | (Self::Boolean { .. }, VariableType::Boolean)
                | (Self::String { .. }, VariableType::String)
                | (Self::Enumeration { .. }, VariableType::Enumeration(_))
        )
    }
}

/// Checks the types `component`'s connectors declare against the variables of its unit.
fn check_connectors(path: &Path, component: &SsdComponent, fmu: &Fmu) -> Result<()> {
    let info = fmu.info();
    for connector in component.connectors.iter().flat_map(|c| &c.connectors) {
        let element = format!("{}: connector `{}`", label(component), connector.name);
        let Some(variable) = info.variable(&connector.name) else {
            return Err(within(path, &element)(Error::UnknownVariable {
                unit: info.model_identifier.clone(),
                name: connector.name.clone(),
            }));
        };
        let ty = connector_type(connector)
            .map_err(|message| ssp_error(path, format!("{}: {message}", label(component))))?;
        if let Some(ty) = ty
            && !ty.declares(&variable.ty)
        {
            return Err(within(path, &element)(Error::WrongType {
                unit: info.model_identifier.clone(),
                name: variable.name.clone(),
                actual: variable.ty.name(),
                expected: ty.name(),
            }));
        }
    }
    Ok(())
}

/// Binds `component`'s inline parameter values in `system`.
fn bind_parameters(path: &Path, system: &mut System, component: &SsdComponent) -> Result<()> {
    let (_, fmu) = system
        .elements()
        .iter()
        .find(|(name, _)| *name == component.name)
        .expect("every component was added");
    let fmu = fmu.clone();
    for binding in component
        .parameter_bindings
        .iter()
        .flat_map(|b| &b.bindings)
    {
        // SSP 1.0: the prefix is prepended to every name of the parameter set.
        let prefix = binding.prefix.as_deref().unwrap_or("");
        for parameter in binding
            .values
            .iter()
            .flat_map(|v| &v.set.parameters.parameters)
        {
            let element = format!("{}: parameter `{}`", label(component), parameter.name);
            let (value, text) = parameter_value(parameter)
                .map_err(|message| ssp_error(path, format!("{}: {message}", label(component))))?;
            let variable = format!("{prefix}{}", parameter.name);
            if let Some(v) = fmu.info().variable(&variable)
                && !value.binds(&v.ty)
            {
                return Err(within(path, &element)(Error::WrongType {
                    unit: fmu.model_identifier().to_owned(),
                    name: v.name.clone(),
                    actual: v.ty.name(),
                    expected: value.name(),
                }));
            }
            system
                .set_parameter(&format!("{}.{variable}", component.name), text)
                .map_err(within(path, &element))?;
        }
    }
    Ok(())
}

/// The file inside the unpacked SSP at `root` that a component's `source` names.
///
/// SSP 1.0 makes a relative URI reference (no scheme, no authority) mandatory for a component
/// packed in the SSP, and that is the only form served: `resources/x.fmu`, `./resources/x.fmu`,
/// percent-encoded or not. A `file:` URI is refused like every other scheme: it names a place
/// on the reader's machine, not an entry of the archive (and an absolute one may name any file
/// there). So are absolute paths, queries and fragments, and anything that leaves the archive:
/// `..`, percent-encoded too, or a symbolic link (of an unpacked folder; an archive's links are
/// refused when it is unpacked).
fn component_file(root: &Path, source: &str) -> std::result::Result<PathBuf, String> {
    if let Some(scheme) = uri_scheme(source) {
        return Err(format!(
            "a URI with scheme `{scheme}:`; only a relative reference into the SSP, such as \
             resources/x.fmu, is served"
        ));
    }
    if source.contains(['?', '#']) {
        return Err("a query or fragment (`?`, `#`) is not supported".into());
    }
    let decoded =
        percent_decoded(source).ok_or("bad percent-encoding (or one that decodes to no UTF-8)")?;
    if let Some(reason) = unsafe_name(&decoded) {
        return Err(reason.into());
    }
    let file = root.join(&decoded);
    match std::fs::canonicalize(&file) {
        Err(_) => Err("it names no file in the SSP".into()),
        Ok(real) if !real.starts_with(root) => {
            Err("it leaves the SSP through a symbolic link".into())
        }
        Ok(real) if real.is_dir() => Err("it names a folder, not an .fmu file".into()),
        Ok(_) => Ok(file),
    }
}

/// The scheme of `reference` if it is an absolute URI (RFC 3986: a letter, then letters,
/// digits, `+`, `-` or `.`, then `:`). A single letter is left alone: it is a Windows drive,
/// refused as an absolute path.
fn uri_scheme(reference: &str) -> Option<&str> {
    let (scheme, _) = reference.split_once(':')?;
    let mut chars = scheme.chars();
    let first = chars.next()?;
    (scheme.len() > 1
        && first.is_ascii_alphabetic()
        && chars.all(|c| c.is_ascii_alphanumeric() || matches!(c, '+' | '-' | '.')))
    .then_some(scheme)
}

/// `text` with its `%XX` escapes decoded; `None` for a bad escape or bytes that are no UTF-8.
fn percent_decoded(text: &str) -> Option<String> {
    let mut bytes = Vec::with_capacity(text.len());
    let mut rest = text.as_bytes();
    while let [first, tail @ ..] = rest {
        rest = tail;
        if *first != b'%' {
            bytes.push(*first);
            continue;
        }
        let hex = tail
            .get(..2)
            .filter(|h| h.iter().all(u8::is_ascii_hexdigit))?;
        bytes.push(u8::from_str_radix(std::str::from_utf8(hex).ok()?, 16).ok()?);
        rest = &tail[2..];
    }
    String::from_utf8(bytes).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemes_are_told_from_paths_and_drives() {
        assert_eq!(uri_scheme("http://host/x.fmu"), Some("http"));
        assert_eq!(uri_scheme("file:///x.fmu"), Some("file"));
        assert_eq!(uri_scheme("file:resources/x.fmu"), Some("file"));
        assert_eq!(uri_scheme("x-tool+v1.2:x"), Some("x-tool+v1.2"));
        assert_eq!(uri_scheme("C:/x.fmu"), None);
        assert_eq!(uri_scheme("resources/x.fmu"), None);
        assert_eq!(uri_scheme("resources/a:b.fmu"), None);
        assert_eq!(uri_scheme("1http://x"), None);
    }

    #[test]
    fn percent_escapes_are_decoded_and_bad_ones_refused() {
        assert_eq!(percent_decoded("a%20b%2Fc").as_deref(), Some("a b/c"));
        assert_eq!(percent_decoded("%2e%2e/x").as_deref(), Some("../x"));
        assert_eq!(percent_decoded("%C3%A9").as_deref(), Some("é"));
        assert_eq!(percent_decoded("plain").as_deref(), Some("plain"));
        for bad in ["%", "%2", "%zz", "%+f", "%ff"] {
            assert_eq!(percent_decoded(bad), None, "{bad}");
        }
    }
}
