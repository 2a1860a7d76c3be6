<?xml version="1.0" encoding="UTF-8"?>
<LandXML version="1.2"><Units><Metric linearUnit="meter"/></Units><Surfaces><Surface name="s"><Definition surfType="TIN"><Pnts><P id="11">5000 1000 50</P><P id="12">5000 1020 50.4</P><P id="13">5010 1020 50.3</P><P id="14">5010 1000 49.9</P></Pnts><Faces><F>11 12 13</F><F i="1">11 13 14</F></Faces></Definition></Surface></Surfaces></LandXML>
