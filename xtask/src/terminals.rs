//! The FMI 3 archive entries of the terminals and icons: the icon drawn by [`super::icons`],
//! the `terminalsAndIcons.xml` generated next to the model description
//! (`pneumatic_robot::fmi3::terminals_and_icons`).

use super::Result;
use pneumatic_robot::declaration::variables::ModelDeclaration;
use pneumatic_robot::fmi3::terminals_and_icons::terminals_and_icons_xml;

/// The FMI 3 archive entries of the terminals and icons: (path in the archive, bytes).
pub fn fmi3_entries(decl: &ModelDeclaration) -> Result<Vec<(String, Vec<u8>)>> {
    let (svg, png) = super::icons::icon(decl)?;
    Ok(vec![
        ("terminalsAndIcons/icon.png".into(), png),
        ("terminalsAndIcons/icon.svg".into(), svg.into_bytes()),
        (
            "terminalsAndIcons/terminalsAndIcons.xml".into(),
            terminals_and_icons_xml(decl).into_bytes(),
        ),
    ])
}
